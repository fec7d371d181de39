"""Numba's on-disk cache, made safe for processes that compile at the same time.

Numba keeps one index file per kernel (signature -> data file) and numbers a new
specialisation's data file after the entries the index holds when it saves. Two
processes that compile different specialisations of one kernel at the same time can
read the same index, take the same number, and leave an index that points one
signature at the other's machine code: the next process that loads it calls code
compiled for other argument types and crashes (Numba issue 4807, open in 0.68).
`bedload warmup`, `bedload sweep --jobs` and a campaign start exactly such processes on
an empty cache.

`lock_numba_cache` makes each save one step under an exclusive lock on a file beside
the index (read the index, take a number, write the index and the data) and each load
a read under a shared lock, so a load never sees an index entry whose data is not yet
written. A cache folder that cannot hold the lock file is read-only: nothing writes it,
so it is read without one.
"""

from __future__ import annotations

import fcntl
import functools
from contextlib import contextmanager

from numba.core.caching import IndexDataCacheFile


@contextmanager
def _locked(index_path: str, mode: int):
    try:
        handle = open(index_path + ".lock", "a")
    except OSError:
        yield
        return
    with handle:
        fcntl.flock(handle, mode)  # released when the file closes
        yield


def _under_lock(method, mode: int):
    @functools.wraps(method)
    def locked(self, *args):
        with _locked(self._index_path, mode):
            return method(self, *args)
    locked.bedload_lock = mode
    return locked


def lock_numba_cache() -> None:
    """Wrap the save and load of Numba's cache files in the locks (once per process)."""
    if getattr(IndexDataCacheFile.save, "bedload_lock", None) is None:
        IndexDataCacheFile.save = _under_lock(IndexDataCacheFile.save, fcntl.LOCK_EX)
        IndexDataCacheFile.load = _under_lock(IndexDataCacheFile.load, fcntl.LOCK_SH)
