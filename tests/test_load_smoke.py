"""Smoke test of the load test: bench/load.py starts the server, drives it with 2 users, stops it.

Functional only (keys, traffic, no errors, no 5xx); the timing targets live in the benchmark.
"""
import json
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from support import HANG, EarlyRun

ROOT = Path(__file__).resolve().parents[1]
#: two users, 40 requests each; its timeouts are the suite's safety net (HANG), not the
#: benchmark's bounds for a quiet machine
LOAD = [sys.executable, str(ROOT / "bench" / "load.py"), "--users", "2", "--requests", "40",
        "--think", "0.1", "0.3", "--duration", "60", "--timeout", str(HANG), "--job-timeout", str(HANG),
        "--json"]


class Early(EarlyRun):
    """The load test in a process of its own, started with the browser tests (tests/conftest.py):
    they wait on a browser most of the time and leave part of a core free, and this module runs
    after them."""
    fixture = "load_run"  #: started when a selected test uses this fixture
    with_browser = True  #: started at the first browser test (if any is selected)
    stop_signal = signal.SIGINT  #: it stops its server
    out = err = None

    @classmethod
    def launch(cls):
        cls.out, cls.err = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
        return subprocess.Popen(LOAD, cwd=ROOT, stdout=cls.out, stderr=cls.err, text=True, start_new_session=True)

    @classmethod
    def result(cls):
        """(exit code, stdout, stderr) once the run has ended."""
        code = cls.proc.wait(HANG)
        cls.out.seek(0)
        cls.err.seek(0)
        return code, cls.out.read(), cls.err.read()

    @classmethod
    def clean_up(cls):
        cls.out.close()
        cls.err.close()


@pytest.fixture(scope="module")
def load_run():
    """(exit code, stdout, stderr) of the load test: the early run's, or one started now."""
    Early.start()
    return Early.result()


@pytest.mark.skipif(sys.platform == "win32", reason="the production server needs gunicorn (POSIX)")
def test_load_two_users_json(load_run):
    code, stdout, stderr = load_run
    assert code == 0, stderr[-3000:]
    lines = [line for line in stdout.splitlines() if line.strip()]
    assert len(lines) == 1, stdout[-2000:]
    r = json.loads(lines[0])
    for key in ("users", "requests", "p50_ms", "p95_ms", "errors", "status_5xx", "background", "ws"):
        assert key in r, key
    assert r["users"] == 2
    assert r["requests"] > 0 and r["callbacks"] > 0 and r["actions"] > 0
    assert r["status_5xx"] == 0, r["error_samples"]
    assert r["errors"] == 0, (r["error_samples"], stderr[-3000:])
    assert r["ws"]["connections"] > 0
    # the simulated page played the features, not only the selection: each answered (a page that
    # never booted had sent the selection alone and passed the checks above)
    for name in ("sync", "surfaces", "point"):  # point: the Argand diagram and the inspector in one answer
        assert r["kinds"].get(name, {}).get("count", 0) > 0, (name, sorted(r["kinds"]))
    assert r["ws"]["shown_p50_ms"] is not None  # the 3D view showed the session's eigenpair
