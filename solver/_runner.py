"""Run sweeps in parallel (local processes or a Dask cluster), cached and resumable.

The grid is split into chunks of gamma rows per law.  Each finished chunk is
stored in the disk cache (npz bytes, keyed by every input and the solver
version), so an interrupted sweep resumes where it stopped and a repeated
one costs nothing.  Workers return npz bytes, never pickled objects.
"""
from __future__ import annotations

import collections
import contextlib
import dataclasses
import json
import multiprocessing as mp
import os
import signal
import threading

import numpy as np

from . import _kernel
from ._cache import FORMAT, SolverCache
from ._interrupt import Interrupted, checkpoint, deferred, held_back, interrupt_in
from ._io import from_npz_bytes, to_npz_bytes
from ._laws import BETA_REF, Mechanism, check_count
from ._sweep import SweepResult, check_sweep, sweep
from ._version import __version__

__all__ = ["run_sweep", "run_sweeps", "concat_rows", "concat_columns"]

CHUNK_ROWS = 24  #: gamma rows per task (roots are shared within a chunk)


def _task(actuation, sensing, signs, gamma, u_e, beta, branches, truncation):
    """One chunk: {key: npz bytes}. Module level so processes and Dask can run it."""
    mechs = [Mechanism(actuation, sensing, s) for s in signs]
    with deferred():  # a signal here stops the chunk between columns, never inside compiled code
        res = sweep(mechs, np.array(gamma), np.array(u_e), beta, branches,
                    progress=lambda done, total: checkpoint(), truncation=truncation)
    return {k: to_npz_bytes(r) for k, r in res.items()}


def _key(args):
    return json.dumps(["sweep-chunk", FORMAT, __version__, *args])


def run_sweep(mechanisms, gamma, u_e, beta: float = BETA_REF, branches: int | None = None,
              workers: int | None = None, scheduler: str | None = None, progress: bool = False,
              use_cache: bool = True, truncation: bool = False) -> dict:
    """Compute critical surfaces in parallel, chunk by chunk, cached.

    The grid is cut into chunks of 24 gamma rows per law; each finished chunk is stored in the disk
    cache, so an interrupted sweep resumes where it stopped and a repeated one is instant. The
    result equals `sweep`'s.

    Parameters
    ----------
    mechanisms : list of Mechanism
        The mechanisms to sweep.
    gamma : array_like of float
        Sensor positions, each in (0, 1].
    u_e : array_like of float
        Flow speeds, each in [1e-6, 40].
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    branches : int, optional
        Number of branches K, 1..14; default `default_branches` of each law.
    workers : int, optional
        Local processes that compute, 1..1024: this one and ``workers - 1`` spawned; default all
        cores.
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``'tcp://host:port'``) to run the chunks
        there instead; every worker needs this package at the same version.
    progress : bool, optional
        Show a progress bar with ETA (tqdm); default False.
    use_cache : bool, optional
        Read and store finished chunks in the disk cache (``$FLUTTER_CACHE_DIR``); default True.
    truncation : bool, optional
        Fill ``truncation_sensitive`` as `sweep` does; default False.

    Returns
    -------
    dict of str to SweepResult
        One result per mechanism, keyed ``'actuation/sensing/sign'``.

    Raises
    ------
    ValueError
        If a value is outside its range (the message names it).
    TypeError
        If a mechanism is not a `Mechanism`, or `truncation` is not a bool.
    Interrupted
        On Ctrl-C (or SIGTERM inside `interrupts`): the workers are stopped first, and the
        exception says how many chunks were saved (a rerun resumes from them).

    See Also
    --------
    sweep : the same in this process.
    run_sweeps : several grids in one pool.

    Examples
    --------
    >>> import solver
    >>> out = solver.run_sweep([solver.CASES[3]], [0.5, 0.85], [5.0], workers=1, use_cache=False)
    >>> round(float(out["moment/slope/+"].c_cr[1, 0]), 4)
    2.2825
    """
    return run_sweeps([(mechanisms, gamma, u_e)], beta, branches, workers, scheduler, progress,
                      use_cache, truncation)


def run_sweeps(grids, beta: float = BETA_REF, branches: int | None = None, workers: int | None = None,
               scheduler: str | None = None, progress: bool = False, use_cache: bool = True,
               truncation: bool = False, desc: str = "sweep") -> dict:
    """Run `run_sweep` for several grids in one pool, with one progress bar.

    Parameters
    ----------
    grids : list of tuple
        ``[(mechanisms, gamma, u_e), ...]``, each as `run_sweep` takes them; a mechanism appears in
        one grid only.
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    branches : int, optional
        Number of branches K, 1..14; default `default_branches` of each law.
    workers : int, optional
        Local processes that compute, 1..1024: this one and ``workers - 1`` spawned; default all
        cores.
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``'tcp://host:port'``) to run the chunks
        there instead; every worker needs this package at the same version.
    progress : bool, optional
        Show a progress bar with ETA (tqdm); default False.
    use_cache : bool, optional
        Read and store finished chunks in the disk cache (``$FLUTTER_CACHE_DIR``); default True.
    truncation : bool, optional
        Fill ``truncation_sensitive`` as `sweep` does; default False.
    desc : str, optional
        Label of the progress bar; default ``'sweep'``.

    Returns
    -------
    dict of str to SweepResult
        One result per mechanism of every grid, keyed ``'actuation/sensing/sign'``.

    Raises
    ------
    ValueError
        If a value is outside its range (the message names it).
    TypeError
        If a mechanism is not a `Mechanism`, or `truncation` is not a bool.
    Interrupted
        On Ctrl-C (or SIGTERM inside `interrupts`): the workers are stopped first, and the
        exception says how many chunks were saved (a rerun resumes from them).

    Examples
    --------
    >>> import solver
    >>> out = solver.run_sweeps([([solver.CASES[3]], [0.85], [5.0]), ([solver.CASES[6]], [0.9], [3.4])],
    ...                         workers=1, use_cache=False)
    >>> sorted(out)
    ['angle/displacement/-', 'moment/slope/+']
    """
    checked = [check_sweep(mechanisms, gamma, u_e, beta, branches) for mechanisms, gamma, u_e in grids]
    if not isinstance(truncation, (bool, np.bool_)):
        raise TypeError(f"truncation must be True or False, got {truncation!r}")
    if workers is None:
        workers = os.cpu_count() or 1
    workers = check_count(workers, "workers", 1, 1024)
    plans = []  # (mechanisms, the tasks of their grid)
    for mechanisms, gamma, u_e, beta in checked:
        gamma, u_e = [float(g) for g in gamma], tuple(float(u) for u in u_e)
        by_law = {}
        for m in mechanisms:
            by_law.setdefault((m.actuation, m.sensing), []).append(m.sign)
        rows = -(-len(gamma) // -(-len(gamma) // CHUNK_ROWS))  # equal chunks of at most CHUNK_ROWS
        plans.append((mechanisms, [(a, s, tuple(sorted(signs)), tuple(gamma[i:i + rows]), u_e, beta,
                                    branches, bool(truncation))
                                   for (a, s), signs in by_law.items()
                                   for i in range(0, len(gamma), rows)]))
    done = _execute([t for _, tasks in plans for t in tasks], workers, scheduler, progress, use_cache, desc)
    return {m.key: concat_rows([from_npz_bytes(done[t][m.key]) for t in tasks  # chunks along gamma
                                if (t[0], t[1]) == (m.actuation, m.sensing)])
            for mechanisms, tasks in plans for m in mechanisms}


def _keys_of(t):
    return [Mechanism(t[0], t[1], sg).key for sg in t[2]]


def _execute(tasks, workers, scheduler, progress, use_cache, desc) -> dict:
    """{task: {key: npz bytes}}, from the cache or computed; Interrupted if stopped."""
    with SolverCache() if use_cache else contextlib.nullcontext() as owner:
        return _execute_in(tasks, workers, scheduler, progress, owner.store() if owner else None, desc)


def _execute_in(tasks, workers, scheduler, progress, cache, desc) -> dict:
    """_execute with cache (a diskcache.Cache, or None: no cache)."""
    done, saved, bar = {}, set(), None

    def finish(t, out):
        done[t] = out
        if cache is not None:
            try:
                for k, v in out.items():  # raw bytes: diskcache stores them without pickle
                    cache.set(_key(t) + k, bytes(v))
                saved.add(t)
            except Exception:
                pass
        if bar:
            bar.update(1)

    try:
        for t in tasks if cache is not None else ():
            try:
                raw = {k: cache.get(_key(t) + k) for k in _keys_of(t)}
                if all(isinstance(v, bytes) for v in raw.values()):
                    for v in raw.values():
                        from_npz_bytes(v)  # validates; a damaged entry raises
                    done[t] = raw
                    saved.add(t)
            except Exception:  # unreadable entry: recompute the chunk
                pass
        todo = [t for t in tasks if t not in done]
        if progress:
            from tqdm import tqdm
            with held_back():  # a bar cut short in its start would not be closed
                bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="chunk", desc=desc,
                           dynamic_ncols=True)
        if not todo:
            pass
        elif scheduler:
            from distributed import Client, as_completed
            with Client(scheduler, timeout="20s") as client:
                futs = {client.submit(_task, *t, pure=False): t for t in todo}
                try:
                    for f in as_completed(futs):
                        finish(futs[f], f.result())
                finally:
                    client.cancel(list(futs))
        elif workers == 1 or len(todo) == 1:
            for t in todo:
                finish(t, _task(*t))
        else:
            _shared(todo, min(workers, len(todo)) - 1, finish)
    except BaseException as exc:  # Ctrl-C, or Interrupted from solver.interrupts()
        stop = interrupt_in(exc)
        if stop is None:
            raise
        raise Interrupted(getattr(stop, "signum", signal.SIGINT), len(saved), len(tasks),
                          cache is not None) from None
    finally:
        if bar:
            bar.close()
    return done


def _ready():
    """A worker's first call: it answers once the worker has started up."""


def _shared(todo, processes, finish):
    """The tasks shared between this process and a pool of `processes` spawned workers.

    A worker starts up in about a second (imports, compiled code loaded); meanwhile this
    process computes, taking tasks from the back of the list, and a worker is handed a task
    from the front only once it has answered `_ready` and each time it finishes one, so no
    task waits on a worker still starting.  finish(task, out) runs in this thread.
    """
    import queue as queue_

    _kernel.warm()  # compiled (first run after an install) here once, not in every worker
    left = collections.deque(todo)
    lock = threading.Lock()
    results = queue_.SimpleQueue()  # (task, out or exception) from the pool's result thread
    in_flight = [0]

    with local_pool(processes) as pool:
        def feed(_=None):
            with lock:
                if not left:
                    return
                t = left.popleft()
                in_flight[0] += 1
            try:
                pool.apply_async(_task, t, callback=lambda out: (results.put((t, out)), feed()),
                                 error_callback=lambda exc: results.put((t, exc)))
            except ValueError:  # the pool was stopped (an interrupt): nothing more to hand out
                results.put((t, None))

        def take(block):
            t, out = results.get() if block else results.get_nowait()
            with lock:
                in_flight[0] -= 1
            if isinstance(out, BaseException):
                raise out
            if out is not None:
                finish(t, out)

        for _ in range(processes):
            pool.apply_async(_ready, callback=feed, error_callback=feed)
        while True:
            with lock:
                t = left.pop() if left else None
            if t is None:
                break
            finish(t, _task(*t))
            while not results.empty():
                take(False)
        while True:
            with lock:
                if not in_flight[0] and results.empty():
                    break
            take(True)


def _ignore_sigint():
    """A pool worker's initializer: SIGINT ignored (only the parent decides; it started
    blocked, see local_pool: one that came meanwhile is discarded here) and then unblocked."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


class _SpawnSigintBlocked(mp.context.SpawnProcess):
    """A spawned process started with SIGINT blocked until its initializer ignores it (from the
    main thread; see local_pool).  Blocked, not ignored, here: a SIGINT to the parent while it
    spawns stays pending and reaches the parent's handler after (ignoring it for those
    milliseconds lost a Ctrl-C that came then); the child inherits the mask through exec."""

    @staticmethod
    def _Popen(process_obj):
        if threading.current_thread() is not threading.main_thread():
            return mp.context.SpawnProcess._Popen(process_obj)
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            return mp.context.SpawnProcess._Popen(process_obj)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)


class _SpawnContext(mp.context.SpawnContext):
    Process = _SpawnSigintBlocked


_SPAWN = _SpawnContext()


@contextlib.contextmanager
def local_pool(processes: int):
    """A pool of spawned worker processes that ignore SIGINT: a terminal's Ctrl-C reaches the
    whole process group, and only the parent decides.  Each worker is started while SIGINT is
    blocked here (the mask is inherited through exec; a few milliseconds per worker), so a
    Ctrl-C while they start up (about a second of imports) stays pending in them and cannot end
    one with a traceback; their initializer ignores it (discarding one pending) and unblocks
    it.  A SIGINT or SIGTERM to the parent while the pool starts is raised once it has started
    (a half-started pool cannot be stopped), never lost.  On any exit but success, e.g.
    an interrupt, the workers are terminated at once, not waited for.  Outside the main thread
    signals are left alone."""
    main = threading.current_thread() is threading.main_thread()
    pending, old = [], {}
    if main:
        old = {s: signal.signal(s, lambda signum, frame: pending.append(signum))
               for s in (signal.SIGINT, signal.SIGTERM)}

    def restore():
        if main:
            for s, h in old.items():
                signal.signal(s, h)
            if pending:
                signal.raise_signal(pending[0])

    try:
        pool = _SPAWN.Pool(processes, initializer=_ignore_sigint)
    except BaseException:
        restore()
        raise
    try:
        restore()
        yield pool
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


def concat_rows(parts) -> SweepResult:
    """Join SweepResults of consecutive gamma rows (one mechanism, one u_e grid) into one.

    Parameters
    ----------
    parts : list of SweepResult
        In order of gamma; a field not computed in one part (None) is not computed in the whole.

    Returns
    -------
    SweepResult
        The whole grid; ``fallbacks`` is the sum of the parts'.

    See Also
    --------
    concat_columns : the same along u_e.

    Examples
    --------
    >>> import solver
    >>> a = solver.sweep([solver.CASES[3]], [0.5], [5.0])["moment/slope/+"]
    >>> b = solver.sweep([solver.CASES[3]], [0.85], [5.0])["moment/slope/+"]
    >>> solver.concat_rows([a, b]).c_cr.shape
    (2, 1)
    """
    return _concat(parts, "gamma", 0)


def concat_columns(parts) -> SweepResult:
    """Join SweepResults of consecutive u_e columns (one mechanism, one gamma grid) into one.

    Parameters
    ----------
    parts : list of SweepResult
        In order of u_e; a field not computed in one part (None) is not computed in the whole.

    Returns
    -------
    SweepResult
        The whole grid; ``fallbacks`` is the sum of the parts'.

    See Also
    --------
    concat_rows : the same along gamma.

    Examples
    --------
    >>> import solver
    >>> a = solver.sweep([solver.CASES[3]], [0.85], [4.0])["moment/slope/+"]
    >>> b = solver.sweep([solver.CASES[3]], [0.85], [5.0])["moment/slope/+"]
    >>> solver.concat_columns([a, b]).u_e.tolist()
    [4.0, 5.0]
    """
    return _concat(parts, "u_e", 1)


def _concat(parts, grid: str, axis: int) -> SweepResult:
    first, arrays = parts[0], {}
    for f in dataclasses.fields(SweepResult):
        vals = [getattr(p, f.name) for p in parts]
        if f.name == grid or any(isinstance(v, np.ndarray) and v.ndim == 2 for v in vals):
            # a field not computed in some part (None) is not computed in the whole
            arrays[f.name] = None if any(v is None for v in vals) else \
                np.concatenate(vals, axis=0 if f.name == grid else axis)
    return dataclasses.replace(first, **arrays, fallbacks=sum(p.fallbacks for p in parts))
