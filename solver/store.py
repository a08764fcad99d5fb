"""Disk stores that never unpickle: the cache plumbing shared by the solver's cache and the app.

Not physics: `solver.store.open_cache(folder, size_limit)` gives a diskcache.Cache
whose values are str/bytes/numbers only (JSON or npz bytes written by the
callers); a pickled entry is refused on reading instead of unpickled.
"""
from __future__ import annotations

from pathlib import Path

import diskcache
from diskcache.core import MODE_PICKLE, UNKNOWN

__all__ = ["SafeDisk", "open_cache"]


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
    return diskcache.Cache(str(folder), size_limit=size_limit, cull_limit=cull_limit, disk=SafeDisk)
