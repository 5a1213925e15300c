#!/usr/bin/env python3
"""Slow and oversized request heads, with no login: does the panel still answer?

Starts touchshelld on the sim board (fresh store, no first-boot calibration), logs in, then
runs one attack while a logged-in client on 127.0.0.1 reads GET /api/status every 0.2 s.
Prints JSON: the status reads' median and worst time and how many failed, the daemon's
resident memory before, at its peak and after, and what the attacker's connections met.

  slowloris     --connections (200) from --addresses loopback addresses (127.0.X.Y), each
                sending a request head one header line every --interval s (4), never ending
                it, for --seconds (30)
  header-flood  --connections (8) each sending a request head of --headers small headers
                (1,000,000, about 14 MB) as fast as the daemon reads them, and again once
                the daemon cuts it, for --seconds
  none          no attack: the same reads and samples, the baseline for memory

    toolchain/dev.sh bench attacks slowloris|header-flood|none [options]
"""
import argparse
import http.client
import json
import socket
import statistics
import threading
import time

from daemon import resident_mb, running_daemon

LOCK = threading.Lock()


def source_of(i, addresses):
    k = i % addresses
    return f"127.0.{1 + k // 250}.{1 + k % 250}"


def open_head(port, source, timeout):
    """A connection from `source` with a request head begun and not ended."""
    s = socket.socket()
    s.settimeout(timeout)
    try:
        s.bind((source, 0))
        s.connect(("127.0.0.1", port))
        s.sendall(b"GET /api/status HTTP/1.1\r\nHost: 127.0.0.1\r\n")
    except OSError:
        s.close()
        raise
    return s


def slowloris(port, args, outcome, stop):
    sockets = []
    for i in range(args.connections):
        try:
            sockets.append(open_head(port, source_of(i, args.addresses), 2))
            outcome["connected"] += 1
        except OSError as e:
            outcome[type(e).__name__] = outcome.get(type(e).__name__, 0) + 1
    line = 0
    while not stop.is_set():
        stop.wait(args.interval)
        line += 1
        for s in list(sockets):
            try:
                s.sendall(f"X-Slow-{line}: {line}\r\n".encode())
            except OSError:
                outcome["closed_by_daemon"] += 1
                sockets.remove(s)
                s.close()
    outcome["open_at_end"] = len(sockets)
    for s in sockets:
        s.close()


def header_flood(port, args, outcome, stop):
    chunk = b"".join(f"X-H{i:07d}: v\r\n".encode() for i in range(10000))

    def one(i):
        # Again and again until the attack's time is up: a connection the daemon cuts is
        # followed by the next.
        while not stop.is_set():
            s = None
            try:
                s = open_head(port, source_of(i, args.addresses), 30)
                for _ in range(args.headers // 10000):
                    if stop.is_set():
                        break
                    s.sendall(chunk)
                s.sendall(b"\r\n")
                reply = s.recv(200).split(b"\r\n")[0].decode(errors="replace")
                key = f"reply {reply}" if reply else "closed_by_daemon"
            except OSError as e:
                key = "closed_by_daemon" if isinstance(e, (ConnectionResetError, BrokenPipeError)) else type(e).__name__
            finally:
                if s:
                    s.close()
            with LOCK:
                outcome[key] = outcome.get(key, 0) + 1

    threads = [threading.Thread(target=one, args=(i,)) for i in range(args.connections)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def nothing(port, args, outcome, stop):
    stop.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("attack", choices=["slowloris", "header-flood", "none"])
    parser.add_argument("--connections", type=int)
    parser.add_argument("--addresses", type=int, default=20)
    parser.add_argument("--interval", type=float, default=4)
    parser.add_argument("--seconds", type=float, default=30)
    parser.add_argument("--headers", type=int, default=1000000)
    args = parser.parse_args()
    if args.connections is None:
        args.connections = 200 if args.attack == "slowloris" else 8
    with running_daemon("attacks") as (daemon, port, cookie):
        rss_before = resident_mb(daemon.pid)
        outcome = {"connected": 0, "closed_by_daemon": 0} if args.attack == "slowloris" else {}
        stop = threading.Event()
        attack = threading.Thread(target={"slowloris": slowloris, "header-flood": header_flood, "none": nothing}[args.attack], args=(port, args, outcome, stop))
        started = time.time()
        attack.start()
        reads, failed, rss_peak = [], 0, rss_before
        while attack.is_alive():
            rss_peak = max(rss_peak, resident_mb(daemon.pid))
            t0 = time.time()
            try:
                connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
                connection.request("GET", "/api/status", headers={"Cookie": cookie})
                ok = connection.getresponse().status == 200
                connection.close()
            except OSError:
                ok = False
            if ok:
                reads.append(time.time() - t0)
            else:
                failed += 1
            if time.time() - started > args.seconds:
                stop.set()
            time.sleep(0.2)
        attack.join()
        time.sleep(1)
        print(json.dumps({"attack": args.attack, "connections": args.connections, "addresses": args.addresses, "attack_s": round(time.time() - started, 1),
                          "attacker": {k: round(v, 1) if isinstance(v, float) else v for k, v in outcome.items()},
                          "status_s": {"median": round(statistics.median(reads), 4) if reads else None,
                                       "max": round(max(reads), 4) if reads else None, "reads": len(reads), "failed": failed},
                          "resident_mb": {"before": round(rss_before, 1), "peak": round(rss_peak, 1), "after": round(resident_mb(daemon.pid), 1)}},
                         indent=2))


if __name__ == "__main__":
    main()
