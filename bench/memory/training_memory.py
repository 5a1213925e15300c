#!/usr/bin/env python3
"""The daemon's memory in training, against a baseline build in the same run.

Runs touchshelld on the sim board in training for --seconds, --runs times, alternating with
--baseline (another touchshelld) when given, each on its own copy of --state-dir (a store
that holds a calibration: a soak's, or a box's; the copy keeps it untouched) or, without it,
on a fresh store whose first boot calibrates first. Samples the status's `process` and
`training` every 5 s once training runs, and prints JSON: per build, the median over runs of
each run's median resident memory, anonymous and file-backed memory, malloc's held and free
memory, sensing's frame sets a second and latency p99, and the ratio of the build's resident
memory to the baseline's.

    toolchain/dev.sh bench memory --state-dir DIR [--seconds 60] [--runs 3] [--baseline OTHER/touchshelld]
"""
import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../web"))
from load_bench import Daemon  # noqa: E402  (the web benchmark's helpers)

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..")
PROCESS = ("resident_mb", "resident_anon_mb", "resident_file_mb", "heap_in_use_mb", "heap_free_mb")


def one_run(binary, state_dir, seconds, log_path):
    work = tempfile.mkdtemp(prefix="touchshell-memory-")
    state = os.path.join(work, "store")
    if state_dir:
        shutil.copytree(state_dir, state, symlinks=True)
    extra = ("--first-boot-calibration", "false") if state_dir else ()
    daemon = Daemon(binary, os.path.join(ROOT, "board/sim"), state, log_path, extra)
    try:
        daemon.log_in()
        daemon.wait_training(900)
        samples = []
        start = time.time()
        while time.time() - start < seconds:
            time.sleep(5)
            _, status = daemon.request("GET", "/api/status")
            process, training = status.get("process") or {}, status.get("training") or {}
            samples.append({**{k: process.get(k) for k in PROCESS}, "allocator": process.get("allocator"),
                            "sensing_fps": training.get("sensing_fps"), "latency_p99_ms": training.get("latency_p99_ms")})
        if not samples:
            raise SystemExit("bench memory: no sample; give --seconds 5 or more")
        run = {k: statistics.median(s[k] for s in samples if s[k] is not None) for k in (*PROCESS, "sensing_fps", "latency_p99_ms")}
        run["allocator"] = samples[-1]["allocator"]
        return run
    finally:
        daemon.process.terminate()
        daemon.process.wait(timeout=60)
        shutil.rmtree(work, ignore_errors=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    build = os.environ.get("TOUCHSHELL_BUILD_DIR", os.path.join(ROOT, "build"))
    parser.add_argument("--daemon", default=os.path.join(build, "firmware/app/touchshelld"))
    parser.add_argument("--baseline", help="another touchshelld, run alternately with --daemon")
    parser.add_argument("--state-dir", help="a store holding a calibration (copied for each run); without it each run calibrates first")
    parser.add_argument("--seconds", type=float, default=60)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--out", default=os.path.join(build, "bench-memory"))
    args = parser.parse_args()
    if args.state_dir and not os.path.isfile(os.path.join(args.state_dir, "touchshell.db")):
        raise SystemExit(f"bench memory: {args.state_dir}: no touchshell.db there (give a daemon's --state-dir)")
    os.makedirs(args.out, exist_ok=True)
    builds = {"build": args.daemon, **({"baseline": args.baseline} if args.baseline else {})}
    runs = {name: [] for name in builds}
    for r in range(args.runs):
        for name, binary in builds.items():
            run = one_run(binary, args.state_dir, args.seconds, os.path.join(args.out, f"{name}-{r}.log"))
            print(f"bench memory: {name} run {r + 1}: {json.dumps(run)}", file=sys.stderr)
            runs[name].append(run)
    result = {"seconds": args.seconds, "runs": args.runs}
    for name, rs in runs.items():
        result[name] = {k: statistics.median(r[k] for r in rs) for k in (*PROCESS, "sensing_fps", "latency_p99_ms")}
        result[name]["allocator"] = rs[-1]["allocator"]
    if args.baseline:
        result["resident_ratio"] = result["build"]["resident_mb"] / result["baseline"]["resident_mb"]
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
