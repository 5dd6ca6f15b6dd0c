"""A real armplan-server for the tests in tests/contract: started on an ephemeral port, always stopped.

  with ServerProcess(binary, ["--workers", "1"]) as server:
      r = request(server.port, "GET", "/healthz")

The server logs JSON (--log-format json); its first line ("event": "listening") names the port. It is
started with PR_SET_PDEATHSIG so that it cannot outlive the test even if the test is killed, and
stop() ends it by SIGTERM (drain), then SIGKILL after a bounded wait. Its workers die with it.
"""
import argparse
import ctypes
import http.client
import json
import os
import signal
import subprocess
import threading
import time

SANITIZED = bool(os.environ.get("ARMPLAN_TEST_SANITIZED"))
# Under the sanitizer presets every solve is ~30x slower: waits for solves scale by this.
SLOWDOWN = 30.0 if SANITIZED else 1.0


def _die_with_parent():
    # Runs in the child between fork and exec: PR_SET_PDEATHSIG (1) = SIGKILL.
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    except Exception:
        pass


class ServerProcess:
    def __init__(self, binary, args=(), startup_timeout_s=30.0 * (3 if SANITIZED else 1), env=None):
        self.binary = binary
        self.lines = []  # every stderr line, as text
        self.listening = None  # the "listening" log object
        self._ready = threading.Event()
        # Under the sanitizers a worker's iteration can outlast the 50 ms grace past a deadline (it is
        # then killed, and its 504 loses the planner's details), and its resident memory stays above
        # any release threshold (shadow memory): the defaults are for release builds.
        sanitized = ["--time-limit-grace-ms", "5000", "--worker-memory-mib", "0"] if SANITIZED else []
        cmd = [binary, "--host", "127.0.0.1", "--port", "0", "--log-format", "json", *sanitized, *args]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     preexec_fn=_die_with_parent, env=env)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        if not self._ready.wait(startup_timeout_s) or self.listening is None:
            self.kill()
            raise RuntimeError(f"{binary} did not start within {startup_timeout_s} s:\n" + "".join(self.lines[-20:]))
        self.port = int(self.listening["port"])
        self.pid = self.proc.pid

    def _read(self):
        for raw in self.proc.stderr:
            line = raw.decode("utf-8", "replace")
            self.lines.append(line)
            if self.listening is None:
                try:
                    obj = json.loads(line)
                except ValueError:
                    obj = None
                if isinstance(obj, dict) and obj.get("event") == "listening":
                    self.listening = obj
                    self._ready.set()
        self._ready.set()  # the process ended (before listening, if it never did)

    def log_objects(self):
        """The JSON objects of the log, and the lines that are not one."""
        objs, bad = [], []
        for line in list(self.lines):
            try:
                obj = json.loads(line)
            except ValueError:
                obj = None
            (objs if isinstance(obj, dict) else bad).append(obj if isinstance(obj, dict) else line)
        return objs, bad

    def worker_pids(self):
        """Process ids of the server's children (its armplan-worker processes), from /proc."""
        pids = []
        for name in os.listdir("/proc"):
            if not name.isdigit():
                continue
            try:
                with open(f"/proc/{name}/stat") as f:
                    stat = f.read()
            except OSError:
                continue
            fields = stat[stat.rfind(")") + 2:].split()
            if len(fields) > 1 and int(fields[1]) == self.proc.pid and fields[0] != "Z":
                pids.append(int(name))
        return pids

    def running(self):
        return self.proc.poll() is None

    def wait(self, timeout_s):
        """The exit code, or None if still running after timeout_s."""
        try:
            return self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        self._reader.join(timeout=5)

    def stop(self, timeout_s=20.0):
        """SIGTERM, then SIGKILL if it has not stopped within timeout_s. The exit code (None if killed)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            rc = self.wait(timeout_s)
            if rc is None:
                self.kill()
                return None
        self._reader.join(timeout=5)
        return self.proc.returncode

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False


class Response:
    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers  # http.client.HTTPMessage: case-insensitive, get_all for repeats
        self.body = body  # bytes

    def header(self, name):
        return self.headers.get(name)

    def json(self):
        return json.loads(self.body.decode("utf-8"))

    def __repr__(self):
        return f"HTTP {self.status} {self.body[:300]!r}"


def request(port, method, path, body=None, headers=None, timeout_s=30.0):
    """One request on its own connection. body: bytes, str, or an iterable of bytes (sent chunked)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout_s)
    try:
        if isinstance(body, str):
            body = body.encode("utf-8")
        kwargs = {}
        if body is not None and not isinstance(body, (bytes, bytearray)):
            kwargs["encode_chunked"] = True
        conn.request(method, path, body=body, headers=dict(headers or {}), **kwargs)
        r = conn.getresponse()
        return Response(r.status, r.headers, r.read())
    finally:
        conn.close()


def wait_until(predicate, timeout_s, interval_s=0.02):
    """Polls predicate() until it returns a true value (returned) or timeout_s passes (None)."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() >= deadline:
            return None
        time.sleep(interval_s)


def test_arguments(*extra):
    """The command line every test here takes: --source-dir (made absolute) and --server, then each
    (flag, keyword arguments of add_argument) of `extra`."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--server", required=True)
    for flag, kwargs in extra:
        ap.add_argument(flag, **kwargs)
    a = ap.parse_args()
    a.source_dir = os.path.abspath(a.source_dir)
    return a
