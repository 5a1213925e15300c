#!/usr/bin/env python3
"""The web panel under load: does sensing keep its frame rate and latency?

Starts touchshelld on the sim board (a fresh store calibrates first, about 30 s; or
--state-dir with a calibrated one), logs in, and alternates unloaded and loaded windows:
loaded is 10 event-stream clients (each from an address of its own) plus a bounded wrk run
(12 connections) on GET /api/status, all on
loopback. After each window it reads the daemon's own sensing figures over the last 10 s
(frame sets a second, capture-to-touches latency p50/p99) from the status. Prints JSON with
the medians of each condition and the loaded/unloaded ratios.

    toolchain/dev.sh bench web [--rounds 3] [--window 12] [--state-dir DIR]
"""
import argparse
import http.client
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

PASSWORD = "bench password"


class Daemon:
    def __init__(self, binary, board, state_dir, log_path, extra_args=()):
        self.log_path = log_path
        self.log = open(log_path, "w")
        self.process = subprocess.Popen(
            [binary, "--board", board, "--state-dir", state_dir, "--web-port", "0", *extra_args],
            stdout=subprocess.DEVNULL, stderr=self.log)
        self.port = None
        deadline = time.time() + 60
        while time.time() < deadline and self.port is None:
            with open(log_path) as f:
                m = re.search(r"web panel: http://127\.0\.0\.1:(\d+)/", f.read())
            if m:
                self.port = int(m.group(1))
            elif self.process.poll() is not None:
                break
            time.sleep(0.1)
        if self.port is None:
            raise SystemExit(f"bench web: touchshelld did not start its web server; see {log_path}")
        self.cookie = ""
        self.csrf = ""

    def request(self, method, path, body=None):
        connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=30)
        headers = {"Content-Type": "application/json"}
        if self.cookie:
            headers["Cookie"] = self.cookie
        if self.csrf:
            headers["X-CSRF-Token"] = self.csrf
        connection.request(method, path, body=json.dumps(body) if body is not None else None, headers=headers)
        reply = connection.getresponse()
        data = reply.read()
        cookie = reply.getheader("Set-Cookie")
        if cookie:
            self.cookie = cookie.split(";")[0]
        connection.close()
        try:
            parsed = json.loads(data)
        except ValueError:
            parsed = None
        if isinstance(parsed, dict) and "csrf" in parsed:
            self.csrf = parsed["csrf"]
        return reply.status, parsed

    def log_in(self):
        status, _ = self.request("GET", "/api/setup")
        _, setup = self.request("GET", "/api/setup")
        if not setup["password_set"]:
            self.request("POST", "/api/setup", {"password": PASSWORD})
        status, reply = self.request("POST", "/api/login", {"password": PASSWORD})
        if status != 200:
            raise SystemExit(f"bench web: cannot log in ({status} {reply}); use a fresh --state-dir")

    def wait_training(self, timeout_s):
        deadline = time.time() + timeout_s
        while time.time() < deadline:
            _, s = self.request("GET", "/api/status")
            if s and s.get("state") in ("training", "degraded") and s.get("training"):
                return
            time.sleep(0.5)
        raise SystemExit(f"bench web: the daemon did not reach training; see {self.log_path}")

    def stop(self):
        self.process.send_signal(signal.SIGTERM)
        code = self.process.wait(timeout=30)
        self.log.close()
        return code


class EventClient(threading.Thread):
    """One event-stream client: reads /api/events until stopped, counting events."""

    def __init__(self, port, cookie, source):
        super().__init__(daemon=True)
        self.port, self.cookie, self.source = port, cookie, source
        self.events = 0
        self.stop = threading.Event()

    def run(self):
        # From an address of its own: the daemon takes at most 16 connections from one, and
        # wrk's 12 come from 127.0.0.1.
        connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=30, source_address=(self.source, 0))
        connection.request("GET", "/api/events", headers={"Cookie": self.cookie})
        reply = connection.getresponse()
        while not self.stop.is_set():
            line = reply.fp.readline()
            if not line:
                break
            if line.startswith(b"event:"):
                self.events += 1
        connection.close()


def sensing(daemon):
    _, s = daemon.request("GET", "/api/status")
    t = s["training"]
    return {"fps": t["sensing_fps"], "p50_ms": t["latency_p50_ms"], "p99_ms": t["latency_p99_ms"]}


def wrk_run(port, cookie, seconds):
    out = subprocess.run(["wrk", "-t2", "-c12", f"-d{seconds}s", "--latency", "-H", f"Cookie: {cookie}",
                          f"http://127.0.0.1:{port}/api/status"], capture_output=True, text=True, check=True).stdout
    rate = re.search(r"Requests/sec:\s+([0-9.]+)", out)
    p99 = re.search(r"99%\s+([0-9.]+)(us|ms|s)", out)
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    scale = {"us": 1e-3, "ms": 1.0, "s": 1e3}
    return {"requests_per_s": float(rate.group(1)) if rate else 0.0,
            "p99_ms": float(p99.group(1)) * scale[p99.group(2)] if p99 else None,
            "non_2xx": int(non2xx.group(1)) if non2xx else 0}


def main():
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--daemon", default=os.path.join(os.environ.get("TOUCHSHELL_BUILD_DIR", os.path.join(root, "build")), "firmware/app/touchshelld"))
    parser.add_argument("--board", default=os.path.join(root, "board/sim"))
    parser.add_argument("--state-dir", help="a store to reuse (calibrated: no first-boot calibration)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--window", type=int, default=12, help="seconds per window (the status covers the last 10 s)")
    parser.add_argument("--clients", type=int, default=10, help="event-stream clients while loaded")
    args = parser.parse_args()
    if shutil.which("wrk") is None:
        raise SystemExit("bench web: wrk is missing (apt-get install wrk; toolchain/setup-host.sh installs it)")
    work = tempfile.mkdtemp(prefix="touchshell-bench-web-")
    state = args.state_dir or os.path.join(work, "state")
    daemon = Daemon(args.daemon, args.board, state, os.path.join(work, "daemon.log"))
    try:
        daemon.log_in()
        print("bench web: waiting for training (a fresh store calibrates first)", file=sys.stderr)
        daemon.wait_training(240)
        time.sleep(args.window)  # settle: the background learnt, the first frames drawn
        unloaded, loaded, wrk, events = [], [], [], []
        for round_ in range(args.rounds):
            time.sleep(args.window)
            unloaded.append(sensing(daemon))
            clients = [EventClient(daemon.port, daemon.cookie, f"127.0.4.{1 + i}") for i in range(args.clients)]
            for c in clients:
                c.start()
            wrk.append(wrk_run(daemon.port, daemon.cookie, args.window))
            loaded.append(sensing(daemon))
            for c in clients:
                c.stop.set()
            events.append(sum(c.events for c in clients))
            print(f"bench web: round {round_ + 1}/{args.rounds}: unloaded {unloaded[-1]}, loaded {loaded[-1]}, wrk {wrk[-1]}", file=sys.stderr)
            time.sleep(1)
        median = lambda rows, key: statistics.median(r[key] for r in rows)
        result = {
            "board": "sim", "rounds": args.rounds, "window_s": args.window, "event_clients": args.clients,
            "unloaded": {k: median(unloaded, k) for k in ("fps", "p50_ms", "p99_ms")},
            "loaded": {k: median(loaded, k) for k in ("fps", "p50_ms", "p99_ms")},
            "wrk_status": {"requests_per_s": median(wrk, "requests_per_s"), "p99_ms": median([w for w in wrk if w["p99_ms"] is not None], "p99_ms"),
                           "non_2xx": sum(w["non_2xx"] for w in wrk)},
            "events_received": events,
        }
        result["ratio"] = {"fps": result["loaded"]["fps"] / result["unloaded"]["fps"],
                           "p99_ms": result["loaded"]["p99_ms"] / result["unloaded"]["p99_ms"]}
        result["within_20_percent"] = result["ratio"]["fps"] >= 0.8 and result["ratio"]["p99_ms"] <= 1.2
        print(json.dumps(result, indent=2))
    finally:
        code = daemon.stop()
        if code != 0:
            print(f"bench web: touchshelld exited with {code}; see {daemon.log_path}", file=sys.stderr)
        if not args.state_dir:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
