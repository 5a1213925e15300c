"""touchshelld on the sim board for the web benchmarks: a fresh store, no first-boot
calibration, any free port, the instructor's password set. Shared by login_flood.py and
attacks.py."""
import contextlib
import http.client
import json
import os
import re
import signal
import subprocess
import tempfile
import time

PASSWORD = "bench password"
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..")


def post(port, path, body, source=None, headers=None):
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60, source_address=(source, 0) if source else None)
    connection.request("POST", path, json.dumps(body), {"Content-Type": "application/json", **(headers or {})})
    reply = connection.getresponse()
    reply.read()
    connection.close()
    return reply.status, reply.getheader("Set-Cookie") or ""


def resident_mb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return None


@contextlib.contextmanager
def running_daemon(name, extra_args=()):
    """Yields (daemon process, port, session cookie)."""
    build = os.environ.get("TOUCHSHELL_BUILD_DIR", os.path.join(ROOT, "build"))
    with tempfile.TemporaryDirectory() as state:
        log_path = os.path.join(state, "daemon.log")
        with open(log_path, "w") as log:
            daemon = subprocess.Popen([os.path.join(build, "firmware/app/touchshelld"), "--board", os.path.join(ROOT, "board/sim"), "--state-dir",
                                       os.path.join(state, "store"), "--first-boot-calibration", "false", "--web-port", "0", *extra_args],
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
                raise SystemExit(f"bench {name}: touchshelld did not start its web server; see {log_path}")
            code, cookie = post(port, "/api/setup", {"password": PASSWORD})
            if code != 200:
                raise SystemExit(f"bench {name}: setting the password gave {code}")
            yield daemon, port, cookie.split(";")[0]
        finally:
            daemon.send_signal(signal.SIGTERM)
            try:
                daemon.wait(timeout=20)
            except subprocess.TimeoutExpired:
                daemon.kill()
                daemon.wait()
