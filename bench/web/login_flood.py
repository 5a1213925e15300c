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
import statistics
import threading
import time

from daemon import post, running_daemon


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--addresses", type=int, default=64)
    parser.add_argument("--logins", type=int, default=320)
    args = parser.parse_args()
    with running_daemon("login-flood") as (daemon, port, cookie):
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


if __name__ == "__main__":
    main()
