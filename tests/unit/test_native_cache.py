"""Numba's on-disk cache under processes that save at the same time (bedload.native.cache).

Unlocked, two processes saving 200 entries each to one kernel's cache lose or cross
about half of them (Numba 0.68 here): each numbers its data file from the index it
read. With bedload.native imported, every entry reads back as what was saved."""

from __future__ import annotations

import subprocess
import sys
import time

from numba.core.caching import IndexDataCacheFile

import bedload.native  # noqa: F401  (the lock, in this process too)

ENTRIES = 200
# One saver: signals it is ready, waits for the start, then saves its entries.
SAVER = """
import sys, time
from pathlib import Path
import bedload.native
from numba.core.caching import IndexDataCacheFile
folder, who = sys.argv[1], sys.argv[2]
cache = IndexDataCacheFile(folder, "kernel", "stamp")
(Path(folder) / f"ready-{who}").touch()
while not (Path(folder) / "go").exists():
    time.sleep(0.001)
for k in range(int(sys.argv[3])):
    cache.save((who, k), (who, k))
"""


def test_concurrent_saves_keep_every_entry(tmp_path):
    savers = [subprocess.Popen([sys.executable, "-c", SAVER, str(tmp_path), who,
                                str(ENTRIES)]) for who in "ab"]
    deadline = time.monotonic() + 60
    while not all((tmp_path / f"ready-{who}").exists() for who in "ab"):
        assert time.monotonic() < deadline, "the savers did not start"
        time.sleep(0.01)
    (tmp_path / "go").touch()
    assert [p.wait(timeout=120) for p in savers] == [0, 0]
    cache = IndexDataCacheFile(str(tmp_path), "kernel", "stamp")
    wrong = [(who, k) for who in "ab" for k in range(ENTRIES)
             if cache.load((who, k)) != (who, k)]
    assert wrong == []


def test_the_lock_is_installed_once():
    from bedload.native.cache import lock_numba_cache
    save = IndexDataCacheFile.save
    lock_numba_cache()
    assert IndexDataCacheFile.save is save and save.bedload_lock
