"""On-disk cache of expensive solver results (diskcache, JSON values: never pickle).

Location: $FLUTTER_CACHE_DIR, else ~/.cache/beam-flutter (created private to
the user), read when a cache is opened.  Keys hold every input and FORMAT; an
unreadable or malformed entry is dropped and recomputed.  Set
FLUTTER_CACHE_DIR=off to disable.

No module state: a `SolverCache` owns its connection and is closed by whoever
opened it (a sweep holds one for its run; `cached_json` one per call, which its
callers memoise in the process).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from .store import open_cache

__all__ = ["FORMAT", "CACHE_ENV", "SolverCache", "cache_folder", "cached_json"]

FORMAT = 2  #: bump when the meaning of a cached value changes
CACHE_ENV = "FLUTTER_CACHE_DIR"  #: environment variable naming the cache folder ('off': none)
SIZE_LIMIT = 2 ** 30  #: bytes; beyond it diskcache evicts the oldest entries


def cache_folder() -> str:
    """The cache folder named now by $FLUTTER_CACHE_DIR (default ~/.cache/beam-flutter), or 'off'."""
    return os.environ.get(CACHE_ENV) or str(Path.home() / ".cache" / "beam-flutter")


class SolverCache:
    """The solver's disk cache at one folder (default: cache_folder() now), opened when first
    used; a context manager that closes it.  `store()` is None when the folder is 'off' or
    cannot be opened (no cache is slower, never wrong)."""

    def __init__(self, folder: str | os.PathLike | None = None):
        self.folder = str(folder) if folder is not None else cache_folder()
        self._store = None  # the diskcache.Cache, False once it could not be opened

    def store(self):
        """The diskcache.Cache, or None when disabled or unavailable."""
        if self._store is None:
            try:
                self._store = False if self.folder == "off" else open_cache(self.folder, SIZE_LIMIT)
            except Exception:  # noqa: BLE001 - no cache is slower, never wrong
                self._store = False
        return None if self._store is False else self._store  # (an empty Cache is falsy)

    def close(self) -> None:
        if self._store is not None and self._store is not False:
            self._store.close()
        self._store = None

    def __enter__(self) -> "SolverCache":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def cached_json(self, key: tuple, compute, encode, decode):
        """decode(value) from the cache under key, else encode(compute()) stored and returned."""
        cache = self.store()
        full = json.dumps(["v", FORMAT, *key])
        if cache is not None:
            try:
                raw = cache.get(full)
                if isinstance(raw, str):
                    return decode(json.loads(raw))
            except Exception:  # noqa: BLE001 - a damaged entry is recomputed
                try:
                    cache.delete(full)
                except Exception:  # noqa: BLE001
                    pass
        result = compute()
        if cache is not None:
            try:
                cache.set(full, json.dumps(encode(result)))
            except Exception:  # noqa: BLE001 - not stored: computed again next time
                pass
        return result


def cached_json(key: tuple, compute, encode, decode):
    """SolverCache().cached_json in the cache folder named now, closed after."""
    with SolverCache() as cache:
        return cache.cached_json(key, compute, encode, decode)
