"""Numba's on-disk cache, made safe for processes that compile at the same time.

Numba keeps one index file per kernel (signature -> data file) and numbers a new
specialisation's data file after the entries the index holds when it saves. Two
processes that compile different specialisations of one kernel at the same time can
read the same index, take the same number, and leave an index that points one
signature at the other's machine code: the next process that loads it calls code
compiled for other argument types and crashes (Numba issue 4807, open in 0.68).
`bedload warmup`, `bedload sweep --jobs` and a campaign start exactly such processes on
an empty cache.

`lock_numba_cache` (called by each module that defines kernels, before its first one, so
that no process loads a kernel without it) makes each save one step under an exclusive
lock on a file beside the index (read the index, take a number, write the index and the
data) and each load a read under a shared lock, so a load never sees an index entry
whose data is not yet written. A cache folder that cannot hold the lock file is
read-only (nothing writes it) and is read without one, as is a file system without
locks. A cache written without the lock may already hold a crossed entry: a load checks
that the compiled code's signature is the one asked for, and where it is not, drops the
entries that share its data file, so that the kernel is compiled again and saved under a
number of its own.
"""

from __future__ import annotations

import fcntl
import functools
from contextlib import contextmanager

from numba.core.caching import IndexDataCacheFile


@contextmanager
def _locked(index_path: str, mode: int):
    """Hold `mode` on the index's lock file; without one where the folder is read-only
    or its file system has no locks (as Numba alone would)."""
    try:
        handle = open(index_path + ".lock", "a")
    except OSError:
        yield
        return
    with handle:
        try:
            fcntl.flock(handle, mode)  # released when the file closes
        except OSError:
            pass
        yield


def _compiled_for(data):
    """The argument types a function's cached compile result was compiled for (its
    reduced form holds the signature fourth), or None for another kind of entry."""
    signature = data[3] if isinstance(data, tuple) and len(data) > 3 else None
    return tuple(signature.args) if hasattr(signature, "args") else None


def _locked_save(save):
    @functools.wraps(save)
    def locked(self, key, data):
        with _locked(self._index_path, fcntl.LOCK_EX):
            return save(self, key, data)
    locked.bedload_lock = True
    return locked


def _checked_load(load):
    @functools.wraps(load)
    def checked(self, key):
        with _locked(self._index_path, fcntl.LOCK_SH):
            data = load(self, key)
        compiled = None if data is None else _compiled_for(data)
        if compiled is None or compiled == tuple(key[0]):
            return data
        with _locked(self._index_path, fcntl.LOCK_EX):
            overloads = self._load_index()
            crossed = overloads.get(key)
            self._save_index({k: v for k, v in overloads.items() if v != crossed})
        return None
    checked.bedload_lock = True
    return checked


def lock_numba_cache() -> None:
    """Wrap the save and load of Numba's cache files in the locks (once per process)."""
    if not getattr(IndexDataCacheFile.save, "bedload_lock", False):
        IndexDataCacheFile.save = _locked_save(IndexDataCacheFile.save)
        IndexDataCacheFile.load = _checked_load(IndexDataCacheFile.load)
