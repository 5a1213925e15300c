#!/usr/bin/env python3
"""The face's landmarks against the shell's on procedural heads of varied proportions,
calibrated: for each seed, a copy of the sim board whose shell has `face_seed` set is
calibrated with `touchshell calibrate` (cameras, scan, projector, table), the default head
is fitted with `touchshell content fit --board` (with landmarks, then by the nose tip alone),
and the fitted face's landmarks are measured against the sim shell's true ones. Prints JSON:
per landmark and over all, the median and worst, both ways.

    bench/fit/varied_heads.py --touchshell build/firmware/cli/touchshell [--seeds 20] [--keep DIR]
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..")


def run_json(args):
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    # The sim's log lines come first on stdout; the JSON is the rest.
    return json.loads(out[out.index("{"):])


def summary(errors):
    return {"median_mm": statistics.median(errors), "worst_mm": max(errors), "count": len(errors)} if errors else None


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--touchshell", required=True, help="the touchshell tool")
    parser.add_argument("--seeds", type=int, default=20, help="face seeds 1..N")
    parser.add_argument("--keep", help="keep each seed's calibration in this folder")
    args = parser.parse_args()
    base = json.load(open(os.path.join(ROOT, "board/sim/board.json")))
    work = args.keep or tempfile.mkdtemp(prefix="varied-heads-")
    results = {"with_landmarks": {}, "nose_tip_alone": {}}
    for seed in range(1, args.seeds + 1):
        folder = os.path.join(work, f"seed{seed}")
        os.makedirs(folder, exist_ok=True)
        board = json.loads(json.dumps(base))
        board["name"] = f"sim-face{seed}"
        board["sim"]["shell"] = {"kind": "procedural_head", "face_seed": seed}
        board["storage"] = {"directory": os.path.join(folder, "var")}
        board_file = os.path.join(folder, "board.json")
        json.dump(board, open(board_file, "w"), indent=2)
        calibration = os.path.join(folder, "calibration")
        subprocess.run([args.touchshell, "calibrate", "--board", board_file, "--out", calibration], check=True,
                       capture_output=True, text=True)
        for way, extra in (("with_landmarks", []), ("nose_tip_alone", ["--nose-only"])):
            fit = run_json([args.touchshell, "content", "fit", "--calibration", calibration, "--board", board_file, "--out",
                            os.path.join(folder, "fitted.glb")] + extra)
            for name, e in fit["landmarks_against_the_shell"]["error_mm"].items():
                if e is not None:
                    results[way].setdefault(name, []).append(e)
        print(f"seed {seed} done", file=sys.stderr)
    out = {"seeds": args.seeds, "geometry": "calibrated (each seed's own touchshell calibrate)"}
    for way, by_name in results.items():
        every = [e for errors in by_name.values() for e in errors]
        out[way] = {"all": summary(every), "by_landmark": {name: summary(e) for name, e in sorted(by_name.items())}}
    print(json.dumps(out, indent=2))
    if not args.keep:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
