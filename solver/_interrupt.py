"""Stopping a long computation cleanly: SIGINT (Ctrl-C) and SIGTERM as one exception.

`interrupts()` makes both signals raise `Interrupted` in the main thread; `run_sweep` stops its
workers when it sees one (or a plain KeyboardInterrupt) and raises `Interrupted` again with the
number of chunks saved in the cache.  The command line says so in one line and exits 128 + the
signal number (130 for SIGINT, 143 for SIGTERM).
"""
from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Interrupted", "interrupts", "held_back", "deferred", "checkpoint", "interrupt_in", "end_leftovers",
           "end_tracker"]


class Interrupted(KeyboardInterrupt):
    """A computation stopped by a signal (SIGINT or SIGTERM): a KeyboardInterrupt that says more.

    Parameters
    ----------
    signum : int, optional
        The signal, ``signal.SIGINT`` (default) or ``signal.SIGTERM``.
    saved : int, optional
        Chunks of the sweep stored in the cache when it stopped (None outside a sweep).
    total : int, optional
        Chunks of the sweep in all (None outside a sweep).
    cached : bool, optional
        Whether the cache is on (a rerun resumes from the saved chunks); default True.

    Attributes
    ----------
    signum, saved, total, cached
        As given.
    exit_code : int
        128 + signum: 130 for SIGINT, 143 for SIGTERM, as the command line exits.

    See Also
    --------
    interrupts : make SIGTERM raise it too.
    run_sweep : raises it after stopping its workers.

    Examples
    --------
    >>> import signal, solver
    >>> stop = solver.Interrupted(signal.SIGTERM, saved=7, total=24)
    >>> stop.exit_code, stop.line()
    (143, 'interrupted: 7 of 24 chunks saved; run the same command to resume')
    """

    def __init__(self, signum: int = signal.SIGINT, saved: int | None = None, total: int | None = None,
                 cached: bool = True):
        super().__init__(signum)
        self.signum, self.saved, self.total, self.cached = int(signum), saved, total, cached

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    def line(self) -> str:
        """The one line a command prints when it stops."""
        if self.total is None:
            return "interrupted; run the same command to resume (finished results are cached)"
        if not self.cached:
            return f"interrupted: {self.saved} of {self.total} chunks saved (the cache is off)"
        return f"interrupted: {self.saved} of {self.total} chunks saved; run the same command to resume"


def end_leftovers(timeout: float = 5.0) -> bool:
    """After an interrupt: end the child processes still running (e.g. the browser a figure
    export drives: SIGTERM, SIGKILL after timeout s) and silence the threads waiting on them.
    True if such threads still run: the caller then exits at once (os._exit) instead of
    waiting for them."""
    import psutil
    threading.excepthook = lambda args: None  # a thread whose browser was ended says nothing
    children = []
    for p in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.Error):  # multiprocessing's tracker ends with us, by itself
            if "multiprocessing.resource_tracker" not in " ".join(p.cmdline()):
                children.append(p)
    for p in children:
        with contextlib.suppress(psutil.Error):
            p.terminate()
    for p in psutil.wait_procs(children, timeout=timeout)[1]:
        with contextlib.suppress(psutil.Error):
            p.kill()
    return any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread())


def end_tracker() -> None:
    """Stop multiprocessing's resource tracker now, if a pool of spawned workers started it.

    The tracker (a child process that unlinks the pool's named semaphores) otherwise ends only
    once this process has exited, so the command's exit left a descendant running.  Called by
    the command line as its last step, after every worker has ended (end_leftovers on an
    interrupt): the locks no longer referenced are collected first, so that the tracker has
    nothing left to clean up and exits at once; this waits for it.
    """
    import gc
    from multiprocessing import resource_tracker
    tracker = resource_tracker._resource_tracker  # the process's one tracker (multiprocessing's own)
    if getattr(tracker, "_pid", None) is None:
        return
    gc.collect()  # the finalizers of collected locks unregister them first
    with contextlib.suppress(OSError, AttributeError):
        tracker._stop()  # closes its pipe; it exits and is reaped here


_deferring = [0]  #: depth of deferred() blocks in the main thread
_held: list[int] = []  #: signals that came inside them, raised at the next checkpoint()


def _raise(signum, frame):
    for s in (signal.SIGINT, signal.SIGTERM):  # a second Ctrl-C must not break the clean-up
        signal.signal(s, signal.SIG_IGN)
    if _deferring[0]:
        _held.append(signum)
        return
    raise Interrupted(signum)


def _main() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def deferred():
    """Inside (main thread), a signal that `interrupts()` turns into Interrupted is held until
    the next `checkpoint()` or the end of the block.  An exception raised by the signal handler
    while compiled code runs (numba calls back into Python) cannot leave it cleanly: it
    becomes a SystemError, reported as a failed computation instead of an interrupt."""
    if not _main():
        yield
        return
    _deferring[0] += 1
    try:
        yield
    finally:
        _deferring[0] -= 1
    checkpoint()


def checkpoint() -> None:
    """Raise Interrupted for a signal held by `deferred()` (main thread; else nothing)."""
    if _held and _main():
        signum = _held[0]
        _held.clear()
        raise Interrupted(signum)


def interrupt_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt behind exc (exc itself, or its cause or context), if any: e.g. the
    SystemError of a signal raised inside compiled code outside a `deferred()` block."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


@contextlib.contextmanager
def held_back():
    """SIGINT and SIGTERM wait until the block is done (for a step that must not be cut short,
    e.g. creating what the clean-up needs); one that came meanwhile is raised at its end."""
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)


@contextlib.contextmanager
def interrupts():
    """Make SIGINT and SIGTERM raise `Interrupted` inside the block (main thread only).

    The previous handlers are restored on leaving the block. Long computations then stop cleanly
    at their next step (never inside compiled code); `run_sweep` stops its workers first.

    Yields
    ------
    None
        The block runs with the handlers installed.

    Raises
    ------
    Interrupted
        Inside the block, when SIGINT or SIGTERM arrives.

    Examples
    --------
    >>> import solver
    >>> with solver.interrupts():
    ...     cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    >>> cp.kind
    'flutter'
    """
    old = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
