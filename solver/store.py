"""Disk stores that never unpickle: the cache plumbing shared by the solver's cache and the app.

Not physics: `solver.store.open_cache(folder, size_limit)` gives a diskcache.Cache
whose values are str/bytes/numbers only (JSON or npz bytes written by the
callers); a pickled entry is refused on reading instead of unpickled.
"""
from __future__ import annotations

import gc
import os
import threading
import weakref
from pathlib import Path

import diskcache
from diskcache.core import MODE_PICKLE, UNKNOWN

__all__ = ["SafeDisk", "open_cache", "track", "close_tracked"]

_OPEN: "weakref.WeakSet[diskcache.Cache]" = weakref.WeakSet()  #: the caches of this process (track)
_INHERITED: list = []  #: in a forked child: its parent's connections, kept open, never used


def track(cache: diskcache.Cache) -> diskcache.Cache:
    """Note a cache of this process, so that a forked child never uses its parent's connections
    (open_cache does this)."""
    _OPEN.add(cache)
    return cache


def close_tracked() -> None:
    """Close this thread's connections of every tracked cache (they reopen when next used)."""
    for cache in list(_OPEN):
        cache.close()


def _abandon_inherited() -> None:
    """In a forked child.  SQLite forbids using or closing a connection carried across fork();
    diskcache closes an inherited one when it sees a new pid.  Every tracked cache gets a fresh
    thread-local store instead (it opens its own connection when first used), and what the
    parent had open, including connections of its other threads awaiting collection, is kept
    and never collected (gc.freeze)."""
    for cache in list(_OPEN):
        _INHERITED.append(cache._local)
        cache._local = threading.local()
    gc.freeze()


os.register_at_fork(after_in_child=_abandon_inherited)


class SafeDisk(diskcache.Disk):
    """A diskcache Disk for str/bytes/number keys and values only: it never pickles, and a
    pickled entry (which only someone able to write the cache could plant) is refused on
    reading instead of unpickled (diskcache's default Disk would run it)."""

    def put(self, key):
        if not isinstance(key, (str, bytes, int, float)):
            raise TypeError(f"cache keys must be str, bytes or numbers, not {type(key).__name__}")
        return super().put(key)

    def get(self, key, raw):
        if not raw:
            raise ValueError("a pickled cache key was refused")
        return super().get(key, raw)

    def store(self, value, read, key=UNKNOWN):
        if not read and not isinstance(value, (str, bytes, int, float)):
            raise TypeError(f"cache values must be str, bytes or numbers, not {type(value).__name__}")
        return super().store(value, read, key=key)

    def fetch(self, mode, filename, value, read):
        if mode == MODE_PICKLE:
            raise ValueError("a pickled cache entry was refused")
        return super().fetch(mode, filename, value, read)


def open_cache(folder, size_limit: int, cull_limit: int = 10) -> diskcache.Cache:
    """A diskcache.Cache at folder (created private to the user) that never unpickles.

    cull_limit: how many of the oldest entries a write past size_limit evicts at once (0: none;
    then call `cull()` after writing, which evicts only as many as needed)."""
    Path(folder).mkdir(parents=True, exist_ok=True, mode=0o700)
    return track(diskcache.Cache(str(folder), size_limit=size_limit, cull_limit=cull_limit, disk=SafeDisk))
