"""On-disk cache of expensive solver results (diskcache, JSON values: never pickle).

Location: $FLUTTER_CACHE_DIR, else ~/.cache/beam-flutter (created private to
the user).  Keys hold every input and FORMAT; an unreadable or malformed
entry is dropped and recomputed.  Set FLUTTER_CACHE_DIR=off to disable.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from .store import open_cache

FORMAT = 2  #: bump when the meaning of a cached value changes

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
