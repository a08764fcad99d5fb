"""Helpers shared by the test modules (imported as `support`; conftest.py is not importable as a
module here, since tests/browser has its own) and by the benchmarks that start the app
(bench/_serve.py)."""
from __future__ import annotations

import contextlib
import io
import socket
import subprocess
import sys
import urllib.error
import urllib.request

#: seconds after which a wait gives up: a safety net against a hang, far above what any step takes
#: on a busy machine. Tests wait for events (wait_until), never for a time tuned to a quiet one.
HANG = 900


def wait_until(predicate, what: str, proc=None, poll: float = 0.2, timeout: float = HANG):
    """Return predicate()'s first true value, checked every `poll` s; fail if proc (a Popen) ends
    first, or after `timeout` s (HANG)."""
    import time
    end = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            out = proc.stdout.read() if proc.stdout else ""
            raise AssertionError(f"the process ended before {what}: {out[-3000:] if out else ''}")
        if time.monotonic() > end:
            raise AssertionError(f"{what}: not after {timeout:g} s")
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


def wait_http(url: str, proc=None, timeout: float = HANG) -> None:
    """Wait until GET url answers 200 (see wait_until: fails if proc ends first)."""
    def ok():
        try:
            got = answer(url)
        except urllib.error.HTTPError:  # e.g. 503 while the app starts
            return False
        return got is not None and got[0] == 200
    wait_until(ok, f"{url} answering", proc, timeout=timeout)


def end_group(proc, sig: int = 9, grace: float = 60.0) -> None:
    """Stop the process group of proc (a Popen started with start_new_session=True) if proc is
    still running: signal sig (default SIGKILL), then SIGKILL after `grace` s; proc is reaped."""
    import os
    import signal
    if proc is None or proc.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, sig)
    try:
        proc.wait(grace)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(HANG)


def free_port() -> int:
    """A free TCP port on the loopback interface."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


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


class Descendants:
    """Every descendant process of `pid` seen while it runs (polled every `poll` s in a thread,
    so that a worker started late is seen too), for a check of what outlived it.

    `outlived()`, called right after the process ended, lists those still running (a zombie is
    not: it has ended, only its exit status is left).
    """

    def __init__(self, pid: int, poll: float = 0.02):
        import threading

        import psutil
        self.root, self.seen, self.what, self.poll = psutil.Process(pid), {}, {}, poll
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True, name=f"descendants-{pid}")
        self._thread.start()

    def _watch(self):
        import psutil
        while not self._done.is_set():
            try:
                for p in self.root.children(recursive=True):
                    p = self.seen.setdefault(p.pid, p)
                    with contextlib.suppress(psutil.Error):  # again: a spawned child execs
                        self.what[p.pid] = " ".join(p.cmdline())[-120:] or self.what.get(p.pid, "")
            except psutil.Error:  # it has ended
                return
            self._done.wait(self.poll)

    def outlived(self) -> list:
        """The descendants seen that still run now (call it right after the process ended), as
        (process, its command line)."""
        import psutil
        self._done.set()
        alive = []
        for p in list(self.seen.values()):
            with contextlib.suppress(psutil.Error):
                if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                    alive.append((p, self.what.get(p.pid, "?")))
        return alive

    def sweep_up(self, alive) -> None:
        """Kill what outlived the process (a failed test leaves nothing running)."""
        import psutil
        for p, _ in alive:
            with contextlib.suppress(psutil.Error):
                p.kill()
        self._thread.join()


class EarlyRun:
    """A long set-up in a process of its own, started at the end of collection (tests/conftest.py,
    pytest_collection_finish) so that it overlaps the tests before its module, which names it
    `Early`.  A subclass gives `fixture` (the fixture that wants it), `launch()` (start the
    process: a Popen in its own session), `result()` (wait for it) and, if it leaves anything,
    `clean_up()`; `with_browser`: started with the first browser test instead."""
    fixture: str = ""
    with_browser = False
    stop_signal = 9  #: what `abandon` sends the process group (SIGKILL unless the run must stop cleanly)
    proc = None

    @classmethod
    def launch(cls) -> subprocess.Popen:
        raise NotImplementedError

    @classmethod
    def start(cls) -> None:
        if cls.proc is None:
            cls.proc = cls.launch()

    @classmethod
    def clean_up(cls) -> None:
        """Remove what the run leaves (its folders and files)."""

    @classmethod
    def abandon(cls) -> None:
        """At the session's end: stop the run if it is still going, and clean up."""
        if cls.proc is not None:
            end_group(cls.proc, cls.stop_signal)
            cls.clean_up()
