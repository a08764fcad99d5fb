"""On-disk cache of expensive solver results (diskcache, JSON values: never pickle).

Location: $FLUTTER_CACHE_DIR, else ~/.cache/beam-flutter (created private to
the user).  Keys hold every input and FORMAT; an unreadable or malformed
entry is dropped and recomputed.  Set FLUTTER_CACHE_DIR=off to disable.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import diskcache
from diskcache.core import MODE_PICKLE, UNKNOWN

FORMAT = 1  #: bump when the meaning of a cached value changes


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

_cache = None


def _open():
    """The shared diskcache.Cache, or None when disabled or unavailable."""
    global _cache
    if _cache is None:
        where = os.environ.get("FLUTTER_CACHE_DIR") or str(Path.home() / ".cache" / "beam-flutter")
        if where == "off":
            _cache = False
            return None
        try:
            _cache = open_cache(where, 2 ** 30)
        except Exception:  # no cache is slower, never wrong
            _cache = False
    return None if _cache is False else _cache


def cached_json(key: tuple, compute, encode, decode):
    """decode(value) from the cache under key, else encode(compute()) stored and returned."""
    cache = _open()
    full = json.dumps(["v", FORMAT, *key])
    if cache is not None:
        try:
            raw = cache.get(full)
            if isinstance(raw, str):
                return decode(json.loads(raw))
        except Exception:
            try:
                cache.delete(full)
            except Exception:
                pass
    result = compute()
    if cache is not None:
        try:
            cache.set(full, json.dumps(encode(result)))
        except Exception:
            pass
    return result
