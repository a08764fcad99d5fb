"""python -m app --production: options from flags and environment, gunicorn workers sharing one
cache, /healthz, clean shutdown, clear errors.  (The browser tests run every page test against
this server too; the Dockerfile test starts it as the container would.)"""
from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import psutil
import pytest

import solver

from app.__main__ import DEFAULTS, parse_args
from support import HANG, answer, wait_until

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_options_flag_over_environment_over_default():
    a = parse_args([], environ={})
    assert (a.host, a.port, a.viser_port, a.workers) == ("127.0.0.1", 8050, 8080, DEFAULTS["workers"])
    assert not a.debug and not a.production
    env = {"FLUTTER_HOST": "0.0.0.0", "FLUTTER_PORT": "9000", "FLUTTER_WORKERS": "5",
           "FLUTTER_APP_CACHE_DIR": "c", "FLUTTER_ATLAS_DIR": "a", "FLUTTER_APP_CACHE_LIMIT_MB": "64"}
    a = parse_args([], environ=env)
    assert (a.host, a.port, a.workers, a.cache_dir, a.atlas, a.cache_limit_mb) == \
        ("0.0.0.0", 9000, 5, "c", "a", 64.0)
    a = parse_args(["--port", "9001", "--host", "127.0.0.1"], environ=env)
    assert (a.host, a.port, a.workers) == ("127.0.0.1", 9001, 5)
    assert parse_args([], environ={}).beam_fps == 20.0
    assert parse_args([], environ={"FLUTTER_BEAM_FPS": "2.5"}).beam_fps == 2.5
    assert parse_args(["--beam-fps", "1"], environ={"FLUTTER_BEAM_FPS": "2.5"}).beam_fps == 1.0


@pytest.mark.parametrize("argv, env, says", [
    ([], {"FLUTTER_PORT": "http"}, "environment variable FLUTTER_PORT: must be an integer port"),
    ([], {"FLUTTER_WORKERS": "0"}, "FLUTTER_WORKERS: must be in 1..64"),
    (["--viser-port", "70000"], {}, "--viser-port: must be in 0..65535"),
    (["--workers", "x"], {}, "--workers: must be an integer"),
    (["--cache-limit-mb", "nan"], {}, "--cache-limit-mb: must be in 1..1048576 MiB"),
    (["--production", "--debug"], {}, "--debug is for the development server"),
    (["--beam-fps", "0"], {}, "--beam-fps: must be in 0.1..60 frames per second"),
    ([], {"FLUTTER_BEAM_FPS": "fast"}, "FLUTTER_BEAM_FPS: must be a number of frames per second"),
])
def test_bad_options_name_the_option(argv, env, says, capsys):
    with pytest.raises(SystemExit) as e:
        parse_args(argv, environ=env)
    assert e.value.code == 2 and says in capsys.readouterr().err


def _get(url):
    with urllib.request.urlopen(url, timeout=HANG) as r:
        return r.status, r.read()


def test_workers_health_private_cache_and_clean_stop(tiny_atlas, tmp_path):
    port, vport = free_port(), free_port()
    proc = subprocess.Popen([sys.executable, "-m", "app", "--production", "--workers", "3",
                             "--port", str(port), "--viser-port", str(vport), "--atlas", str(tiny_atlas),
                             "--cache-dir", str(tmp_path / "cache")], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        status, body = wait_until(lambda: answer(f"http://127.0.0.1:{port}/healthz"), "the server answered",
                                  proc)
        assert status == 200 and json.loads(body) == {"status": "ok", "version": solver.__version__,
                                                      "atlas": "ok", "cache": "ok"}
        tree = psutil.Process(proc.pid).children(recursive=True)
        master = [p for p in psutil.Process(proc.pid).children() if "gunicorn" in " ".join(p.cmdline())]
        assert len(master) == 1 and len(master[0].children()) == 3  # the workers
        for _ in range(6):  # spread over the workers
            assert _get(f"http://127.0.0.1:{port}/")[0] == 200
        # a worker killed: gunicorn replaces it and the app keeps serving
        victim = master[0].children()[0]
        victim.kill()
        wait_until(lambda: victim.pid not in [w.pid for w in master[0].children()]
                   and len(master[0].children()) == 3, "gunicorn replaced the killed worker")
        assert all(_get(f"http://127.0.0.1:{port}/healthz")[0] == 200 for _ in range(6))
        tree = psutil.Process(proc.pid).children(recursive=True)
        assert (tmp_path / "cache" / "memo" / "cache.db").exists()
        assert oct((tmp_path / "cache").stat().st_mode & 0o777) == "0o700"
        # a second server on the same port: a clear error, not a traceback
        r = subprocess.run([sys.executable, "-m", "app", "--production", "--no-3d", "--port", str(port),
                            "--cache-dir", str(tmp_path / "c2")], cwd=ROOT, capture_output=True,
                           text=True, timeout=HANG)
        assert r.returncode == 2 and f"--port {port}" in r.stderr and "Traceback" not in r.stderr
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(HANG)
    assert proc.returncode == 0
    _, alive = psutil.wait_procs(tree, timeout=HANG)  # every process of the tree ends
    assert not [p for p in alive if p.status() != psutil.STATUS_ZOMBIE]
