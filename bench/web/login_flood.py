#!/usr/bin/env python3
"""A login flood from many addresses: does the panel still answer a logged-in instructor?

Starts touchshelld on the sim board with a fresh store (no first-boot calibration), sets the
password, then sends wrong logins from --addresses loopback addresses (127.0.X.Y: the whole
127/8 is this machine) on one thread each, --logins in all, while a logged-in client reads
GET /api/status every 0.1 s. Prints JSON: the replies' status codes, and the status reads'
median and worst time.

    toolchain/dev.sh bench login-flood [--addresses 64] [--logins 320]
"""
import argparse
import http.client
import json
import os
import re
import signal
import statistics
import subprocess
import tempfile
import threading
import time

PASSWORD = "bench password"


def post(port, path, body, source=None):
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60, source_address=(source, 0) if source else None)
    connection.request("POST", path, json.dumps(body), {"Content-Type": "application/json"})
    reply = connection.getresponse()
    reply.read()
    connection.close()
    return reply.status, reply.getheader("Set-Cookie") or ""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--addresses", type=int, default=64)
    parser.add_argument("--logins", type=int, default=320)
    args = parser.parse_args()
    build = os.environ.get("TOUCHSHELL_BUILD_DIR", os.path.join(os.path.dirname(__file__), "../../build"))
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..")
    with tempfile.TemporaryDirectory() as state:
        log_path = os.path.join(state, "daemon.log")
        with open(log_path, "w") as log:
            daemon = subprocess.Popen([os.path.join(build, "firmware/app/touchshelld"), "--board", os.path.join(root, "board/sim"), "--state-dir",
                                       os.path.join(state, "store"), "--first-boot-calibration", "false", "--web-port", "0"],
                                      stdout=subprocess.DEVNULL, stderr=log)
        try:
            port = None
            deadline = time.time() + 60
            while port is None and time.time() < deadline and daemon.poll() is None:
                with open(log_path) as f:
                    m = re.search(r"web panel: http://127\.0\.0\.1:(\d+)/", f.read())
                port = int(m.group(1)) if m else None
                time.sleep(0.1)
            if port is None:
                raise SystemExit(f"bench login-flood: touchshelld did not start its web server; see {log_path}")
            code, cookie = post(port, "/api/setup", {"password": PASSWORD})
            if code != 200:
                raise SystemExit(f"bench login-flood: setting the password gave {code}")
            cookie = cookie.split(";")[0]
            codes, lock = {}, threading.Lock()

            def attacker(i):
                source = f"127.0.{1 + i // 250}.{1 + i % 250}"
                for k in range(args.logins // args.addresses):
                    try:
                        code, _ = post(port, "/api/login", {"password": f"guess {i} {k}"}, source)
                    except OSError as e:
                        code = type(e).__name__
                    with lock:
                        codes[str(code)] = codes.get(str(code), 0) + 1

            threads = [threading.Thread(target=attacker, args=(i,)) for i in range(args.addresses)]
            started = time.time()
            for t in threads:
                t.start()
            reads = []
            while any(t.is_alive() for t in threads):
                connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
                t0 = time.time()
                connection.request("GET", "/api/status", headers={"Cookie": cookie})
                connection.getresponse().read()
                reads.append(time.time() - t0)
                connection.close()
                time.sleep(0.1)
            for t in threads:
                t.join()
            print(json.dumps({"addresses": args.addresses, "logins": args.logins, "flood_s": round(time.time() - started, 1), "replies": codes,
                              "status_s": {"median": round(statistics.median(reads), 4) if reads else None,
                                           "max": round(max(reads), 4) if reads else None, "reads": len(reads)}}, indent=2))
        finally:
            daemon.send_signal(signal.SIGTERM)
            daemon.wait(timeout=10)


if __name__ == "__main__":
    main()
