"""Run sweeps in parallel (local processes or a Dask cluster), cached and resumable.

The grid is split into chunks of gamma rows per law.  Each finished chunk is
stored in the disk cache (npz bytes, keyed by every input and the solver
version), so an interrupted sweep resumes where it stopped and a repeated
one costs nothing.  Workers return npz bytes, never pickled objects.
"""
from __future__ import annotations

import dataclasses
import json
import os

import numpy as np

from ._cache import FORMAT, _open
from ._io import from_npz_bytes, to_npz_bytes
from ._laws import BETA_REF, Mechanism, check_count
from ._sweep import SweepResult, check_sweep, sweep

__all__ = ["run_sweep"]

CHUNK_ROWS = 24  #: gamma rows per task (roots are shared within a chunk)


def _task(actuation, sensing, signs, gamma, u_e, beta, branches, truncation):
    """One chunk: {key: npz bytes}. Module level so processes and Dask can run it."""
    mechs = [Mechanism(actuation, sensing, s) for s in signs]
    res = sweep(mechs, np.array(gamma), np.array(u_e), beta, branches, truncation=truncation)
    return {k: to_npz_bytes(r) for k, r in res.items()}


def _key(args):
    from . import __version__
    return json.dumps(["sweep-chunk", FORMAT, __version__, *args])


def run_sweep(mechanisms, gamma, u_e, beta: float = BETA_REF, branches: int | None = None,
              workers: int | None = None, scheduler: str | None = None, progress: bool = False,
              use_cache: bool = True, truncation: bool = False) -> dict:
    """Critical surfaces {key: SweepResult} computed in parallel, chunk by chunk.

    workers: local processes (default: all cores); scheduler: address of a running
    Dask distributed scheduler ('tcp://host:port') to run the chunks there instead;
    truncation: fill truncation_sensitive as solver.sweep does.
    """
    mechanisms, gamma, u_e, beta = check_sweep(mechanisms, gamma, u_e, beta, branches)
    if not isinstance(truncation, (bool, np.bool_)):
        raise TypeError(f"truncation must be True or False, got {truncation!r}")
    gamma, u_e = [float(g) for g in gamma], [float(u) for u in u_e]
    if workers is None:
        workers = os.cpu_count() or 1
    workers = check_count(workers, "workers", 1, 1024)
    by_law = {}
    for m in mechanisms:
        by_law.setdefault((m.actuation, m.sensing), []).append(m.sign)
    tasks = []
    for (a, s), signs in by_law.items():
        for i in range(0, len(gamma), CHUNK_ROWS):
            tasks.append((a, s, tuple(sorted(signs)), tuple(gamma[i:i + CHUNK_ROWS]), tuple(u_e),
                          beta, branches, bool(truncation)))
    cache = _open() if use_cache else None
    done = {}
    keys_of = lambda t: [Mechanism(t[0], t[1], sg).key for sg in t[2]]
    for t in tasks:
        if cache is None:
            break
        try:
            raw = {k: cache.get(_key(t) + k) for k in keys_of(t)}
            if all(isinstance(v, bytes) for v in raw.values()):
                for v in raw.values():
                    from_npz_bytes(v)  # validates; a damaged entry raises
                done[t] = raw
        except Exception:  # unreadable entry: recompute the chunk
            pass
    todo = [t for t in tasks if t not in done]
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="chunk",
                   desc="sweep", dynamic_ncols=True)

    def finish(t, out):
        done[t] = out
        if cache is not None:
            try:
                for k, v in out.items():  # raw bytes: diskcache stores them without pickle
                    cache.set(_key(t) + k, bytes(v))
            except Exception:
                pass
        if bar:
            bar.update(1)

    if todo:
        if scheduler:
            from distributed import Client, as_completed
            with Client(scheduler, timeout="20s") as client:
                futs = {client.submit(_task, *t, pure=False): t for t in todo}
                for f in as_completed(futs):
                    finish(futs[f], f.result())
        elif workers == 1 or len(todo) == 1:
            for t in todo:
                finish(t, _task(*t))
        else:
            from concurrent.futures import ProcessPoolExecutor, as_completed as done_iter
            import multiprocessing as mp
            with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as ex:
                futs = {ex.submit(_task, *t): t for t in todo}
                for f in done_iter(futs):
                    finish(futs[f], f.result())
    if bar:
        bar.close()
    # assemble chunks along gamma
    out = {}
    for m in mechanisms:
        parts = [from_npz_bytes(done[t][m.key]) for t in tasks
                 if (t[0], t[1]) == (m.actuation, m.sensing)]
        out[m.key] = concat_rows(parts)
    return out


def concat_rows(parts) -> SweepResult:
    """SweepResults of consecutive gamma rows (one mechanism, one u_e grid) as one."""
    first, arrays = parts[0], {}
    for f in dataclasses.fields(SweepResult):
        vals = [getattr(p, f.name) for p in parts]
        if f.name == "gamma" or any(isinstance(v, np.ndarray) and v.ndim == 2 for v in vals):
            # a field not computed in some part (None) is not computed in the whole
            arrays[f.name] = None if any(v is None for v in vals) else np.concatenate(vals, axis=0)
    return dataclasses.replace(first, **arrays, fallbacks=sum(p.fallbacks for p in parts))
