"""Helpers shared by the test modules (imported as `support`; conftest.py is not importable as a
module here, since tests/browser has its own)."""
from __future__ import annotations

import contextlib
import io
import subprocess
import sys
import urllib.error
import urllib.request

#: seconds after which a wait gives up: a safety net against a hang, far above what any step takes
#: on a busy machine. Tests wait for events (wait_until), never for a time tuned to a quiet one.
HANG = 900


def wait_until(predicate, what: str, proc=None, poll: float = 0.2):
    """Return predicate()'s first true value, checked every `poll` s; fail if proc (a Popen) ends
    first, or after HANG s."""
    import time
    end = time.monotonic() + HANG
    while True:
        value = predicate()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            out = proc.stdout.read() if proc.stdout else ""
            raise AssertionError(f"the process ended before {what}: {out[-3000:] if out else ''}")
        if time.monotonic() > end:
            raise AssertionError(f"{what}: not after {HANG} s")
        time.sleep(poll)


def answer(url: str):
    """(status, body) of GET url, or None while nothing listens there (an HTTP error is raised)."""
    try:
        with urllib.request.urlopen(url, timeout=HANG) as r:
            return r.status, r.read()
    except urllib.error.HTTPError:
        raise
    except OSError:
        return None


def cli(*args, process=False, cwd=None):
    """(exit code, stdout, stderr) of `python -m solver ARGS`: solver.__main__.main in this
    process (the same code, without an interpreter start per call), or a real process."""
    if process:
        p = subprocess.run([sys.executable, "-m", "solver", *args], capture_output=True, text=True,
                           timeout=HANG, cwd=cwd)
        return p.returncode, p.stdout, p.stderr
    from solver.__main__ import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse: --help, --version, bad flags
            code = exc.code
    return code, out.getvalue(), err.getvalue()
