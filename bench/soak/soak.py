#!/usr/bin/env python3
"""The soak: a day's use of the box on the sim board, sped up, with what the daemon holds
sampled, so that anything that grows without bound shows.

Starts touchshelld on the sim board with a fresh store (its first boot calibrates), sets the
password, and for --minutes (default 60):
- the sim finger taps the face every --tap-s seconds (POST /api/sim/finger), at a few spots;
- the patient's mode switches every minute (PUT /api/findings, normal and neurological);
- the box recalibrates every --recalibrate-min minutes (POST /api/calibration: the scan, the
  projector and the table, as the button does);
- panel clients come and go: an event stream opens every 10 s and closes 5 to 15 s later,
  the status is read every second and the projector's preview every 5 s.
Every 10 s it samples the daemon: resident memory, open files and threads (from /proc), the
store's size on disk, and the status's sensing rate.

Writes soak.json (every sample, every action's count and the summary) and soak.svg (a plot
of each quantity over time, recalibrations marked) into --out, and prints the summary as
JSON: per quantity, the median of the second quarter and of the last quarter of the run, and
the least-squares slope per hour over its second half.

    toolchain/dev.sh bench soak [--minutes 60] [--out build/soak]
"""
import argparse
import http.client
import json
import os
import random
import shutil
import statistics
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../web"))
from load_bench import Daemon, EventClient  # noqa: E402  (the web benchmark's helpers)

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..")
SPOTS = [(900, 520), (1010, 540), (960, 460), (930, 610), (990, 600)]  # projector pixels on the default head's face
QUANTITIES = [("resident_mb", "resident memory (MB)"), ("heap_in_use_mb", "malloc: held (MB)"), ("open_files", "open files"),
              ("threads", "threads"), ("store_mb", "store on disk (MB)")]


def proc_sample(pid):
    sample = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                sample["resident_mb"] = int(line.split()[1]) / 1024
            elif line.startswith("Threads:"):
                sample["threads"] = int(line.split()[1])
    sample["open_files"] = len(os.listdir(f"/proc/{pid}/fd"))
    return sample


def folder_mb(path):
    total, seen = 0, set()
    for folder, _, files in os.walk(path):
        for name in files:
            try:
                st = os.stat(os.path.join(folder, name))
            except OSError:
                continue  # a temporary file gone between the listing and the size
            if (st.st_dev, st.st_ino) not in seen:  # a hard link (a table and its blob) is one copy
                seen.add((st.st_dev, st.st_ino))
                total += st.st_size
    return total / 1e6


class PanelClient(threading.Thread):
    """A panel that comes and goes: the web benchmark's event-stream client, opened every 10 s
    and closed 5 to 15 s later. A stream that ended before it was closed counts as failed."""

    def __init__(self, daemon, stop):
        super().__init__(daemon=True)
        self.port, self.cookie, self.stop = daemon.port, daemon.cookie, stop
        self.opened = self.events = self.failures = 0

    def run(self):
        rng = random.Random(7)
        while not self.stop.is_set():
            client = EventClient(self.port, self.cookie, "127.0.3.1")
            client.start()
            self.opened += 1
            self.stop.wait(rng.uniform(5, 15))
            self.failures += not client.is_alive()
            client.stop.set()
            client.join(timeout=20)
            self.events += client.events
            self.stop.wait(10)


def slope_per_hour(points):
    if len(points) < 2:
        return 0.0
    ts = [t for t, _ in points]
    vs = [v for _, v in points]
    mt, mv = statistics.fmean(ts), statistics.fmean(vs)
    den = sum((t - mt) ** 2 for t in ts)
    return 0.0 if den == 0 else sum((t - mt) * (v - mv) for t, v in points) / den * 3600


def summary(samples):
    out = {}
    n = len(samples)
    for key, _ in QUANTITIES:
        series = [(s["t_s"], s[key]) for s in samples if s.get(key) is not None]
        if len(series) < 8:
            continue
        q = len(series) // 4
        out[key] = {"second_quarter_median": statistics.median(v for _, v in series[q:2 * q]),
                    "last_quarter_median": statistics.median(v for _, v in series[-q:]),
                    "max": max(v for _, v in series),
                    "slope_per_hour_second_half": slope_per_hour(series[len(series) // 2:])}
    out["samples"] = n
    return out


def svg_plot(samples, marks, path):
    """Each quantity against minutes, one panel under another; recalibrations as grey lines."""
    width, panel, left, top = 900, 170, 70, 30
    height = top + panel * len(QUANTITIES) + 30
    end_min = max(s["t_s"] for s in samples) / 60 if samples else 1
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">',
             f'<rect width="{width}" height="{height}" fill="white"/>',
             f'<text x="{left}" y="18" font-size="14">touchshelld on the sim board: {end_min:.0f} min of soak (grey: recalibrations)</text>']
    for i, (key, label) in enumerate(QUANTITIES):
        series = [(s["t_s"] / 60, s[key]) for s in samples if s.get(key) is not None]
        y0 = top + i * panel
        plot_h = panel - 40
        parts.append(f'<text x="{left}" y="{y0 + 12}">{label}</text>')
        if not series:
            continue
        lo, hi = min(v for _, v in series), max(v for _, v in series)
        lo, hi = (0, hi * 1.1) if lo >= 0 else (lo, hi)
        hi = hi if hi > lo else lo + 1
        def x(m):
            return left + (width - left - 20) * m / end_min
        def y(v):
            return y0 + 20 + plot_h * (1 - (v - lo) / (hi - lo))
        for m in marks:
            parts.append(f'<line x1="{x(m / 60):.1f}" y1="{y0 + 20}" x2="{x(m / 60):.1f}" y2="{y0 + 20 + plot_h}" stroke="#bbb"/>')
        parts.append(f'<line x1="{left}" y1="{y0 + 20 + plot_h}" x2="{width - 20}" y2="{y0 + 20 + plot_h}" stroke="black"/>')
        parts.append(f'<text x="{left - 6}" y="{y(hi) + 4:.1f}" text-anchor="end">{hi:.0f}</text>')
        parts.append(f'<text x="{left - 6}" y="{y(lo) + 4:.1f}" text-anchor="end">{lo:.0f}</text>')
        points = " ".join(f"{x(m):.1f},{y(v):.1f}" for m, v in series)
        parts.append(f'<polyline points="{points}" fill="none" stroke="#1f5fa8" stroke-width="1.5"/>')
    parts.append(f'<text x="{width // 2}" y="{height - 8}" text-anchor="middle">minutes</text></svg>')
    with open(path, "w") as f:
        f.write("\n".join(parts))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=60)
    parser.add_argument("--tap-s", type=float, default=3)
    parser.add_argument("--recalibrate-min", type=float, default=10)
    parser.add_argument("--out", default=os.path.join(ROOT, "build/soak"))
    args = parser.parse_args()
    build = os.environ.get("TOUCHSHELL_BUILD_DIR", os.path.join(ROOT, "build"))
    os.makedirs(args.out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="touchshell-soak-")
    state = os.path.join(work, "store")
    daemon = Daemon(os.path.join(build, "firmware/app/touchshelld"), os.path.join(ROOT, "board/sim"), state, os.path.join(args.out, "daemon.log"))
    counts = {"taps": 0, "taps_refused": 0, "mode_switches": 0, "recalibrations": 0, "recalibrations_refused": 0, "status_reads": 0,
              "status_failures": 0, "previews": 0}
    samples, marks = [], []
    stop = threading.Event()
    try:
        daemon.log_in()
        print("soak: waiting for the first boot's calibration", file=sys.stderr)
        daemon.wait_training(900)
        panel = PanelClient(daemon, stop)
        panel.start()
        rng = random.Random(2026)
        start = time.time()
        next_tap = next_mode = next_sample = next_preview = start
        next_calibration = start + args.recalibrate_min * 60
        neurological = False
        while time.time() - start < args.minutes * 60:
            now = time.time()
            if now >= next_sample:
                s = {"t_s": now - start, **proc_sample(daemon.process.pid), "store_mb": folder_mb(state)}
                code, status = daemon.request("GET", "/api/status")
                if code == 200 and status and status.get("training"):
                    s["sensing_fps"] = status["training"].get("sensing_fps")
                s["state"] = status.get("state") if status else None
                for key in ("heap_in_use_mb", "heap_free_mb", "resident_anon_mb", "resident_file_mb"):
                    if status and status.get("process"):
                        s[key] = status["process"].get(key)
                samples.append(s)
                print(f"soak: {s['t_s'] / 60:5.1f} min  {s['resident_mb']:6.1f} MB  {s['open_files']} files  {s['threads']} threads  "
                      f"store {s['store_mb']:.2f} MB  heap {s.get('heap_in_use_mb') or 0:.0f} held {s.get('heap_free_mb') or 0:.0f} free  "
                      f"{s['state']}", file=sys.stderr)
                next_sample += 10
            if now >= next_tap:
                u, v = rng.choice(SPOTS)
                code, _ = daemon.request("POST", "/api/sim/finger", {"points": [{"u": u, "v": v, "t_s": 0}, {"u": u + 20, "v": v, "t_s": 0.4}]})
                counts["taps" if code // 100 == 2 else "taps_refused"] += 1  # 202: accepted
                next_tap += args.tap_s
            if now >= next_mode:
                neurological = not neurological
                code, _ = daemon.request("PUT", "/api/findings", {"mode": "neurological" if neurological else "normal", "facial_palsy": 2 if neurological else 0})
                counts["mode_switches"] += code == 200
                next_mode += 60
            if now >= next_calibration:
                code, _ = daemon.request("POST", "/api/calibration")
                counts["recalibrations" if code // 100 == 2 else "recalibrations_refused"] += 1  # 202: started
                marks.append(now - start)
                next_calibration += args.recalibrate_min * 60
            if now >= next_preview:
                connection = http.client.HTTPConnection("127.0.0.1", daemon.port, timeout=30)
                connection.request("GET", "/api/projector/preview.jpg", headers={"Cookie": daemon.cookie})
                counts["previews"] += connection.getresponse().status == 200
                connection.close()
                next_preview += 5
            code, _ = daemon.request("GET", "/api/status")
            counts["status_reads" if code == 200 else "status_failures"] += 1
            time.sleep(max(0.0, 1.0 - (time.time() - now)))
        stop.set()
        panel.join(timeout=20)
        counts.update({"event_streams_opened": panel.opened, "events_read": panel.events, "event_stream_failures": panel.failures})
        result = {"minutes": args.minutes, "counts": counts, "summary": summary(samples), "recalibrations_at_s": marks}
        with open(os.path.join(args.out, "soak.json"), "w") as f:
            json.dump({**result, "samples": samples}, f, indent=1)
        svg_plot(samples, marks, os.path.join(args.out, "soak.svg"))
        print(json.dumps(result, indent=2))
    finally:
        stop.set()
        code = daemon.stop()
        if code != 0:
            print(f"soak: touchshelld exited with {code}; see {os.path.join(args.out, 'daemon.log')}", file=sys.stderr)
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
