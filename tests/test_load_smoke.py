"""Smoke test of the load test: bench/load.py starts the server, drives it with 2 users, stops it.

Functional only (keys, traffic, no errors, no 5xx); the timing targets live in the benchmark.
"""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from support import HANG

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(sys.platform == "win32", reason="the production server needs gunicorn (POSIX)")
def test_load_two_users_json():
    p = subprocess.run([sys.executable, str(ROOT / "bench" / "load.py"), "--users", "2",
                        "--requests", "40", "--think", "0.1", "0.3", "--duration", "60", "--json"],
                       cwd=ROOT, capture_output=True, text=True, timeout=HANG)
    assert p.returncode == 0, p.stderr[-3000:]
    lines = [line for line in p.stdout.splitlines() if line.strip()]
    assert len(lines) == 1, p.stdout[-2000:]
    r = json.loads(lines[0])
    for key in ("users", "requests", "p50_ms", "p95_ms", "errors", "status_5xx", "background", "ws"):
        assert key in r, key
    assert r["users"] == 2
    assert r["requests"] > 0 and r["callbacks"] > 0 and r["actions"] > 0
    assert r["status_5xx"] == 0, r["error_samples"]
    assert r["errors"] == 0, (r["error_samples"], p.stderr[-3000:])
    assert r["ws"]["connections"] > 0
