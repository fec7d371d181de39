"""Numba's on-disk cache under processes that save at the same time (bedload.native.cache).

Unlocked (Numba 0.68), two processes saving entries to one kernel's cache at once can
lose or cross them: each numbers its data file from the index it read. With the lock
(`lock_numba_cache`, which the modules that define kernels call), every entry reads back
as what was saved."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import time

from numba.core.caching import IndexDataCacheFile

from bedload.native.cache import lock_numba_cache

lock_numba_cache()  # in this process too

ENTRIES = 200
# One saver: signals it is ready, waits for the start, then saves its entries.
SAVER = """
import sys, time
from pathlib import Path
from bedload.native.cache import lock_numba_cache
from numba.core.caching import IndexDataCacheFile
lock_numba_cache()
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
    save = IndexDataCacheFile.save
    lock_numba_cache()
    assert IndexDataCacheFile.save is save and save.bedload_lock


KERNEL = """
from numba import njit


@njit(cache=True)
def plus_one(x):
    return x + 1
"""
CALL = """
import sys
sys.path.insert(0, sys.argv[1])
from bedload.native.cache import lock_numba_cache
lock_numba_cache()
from kernel import plus_one
print(repr(plus_one(1)), repr(plus_one(1.5)))
"""


def _entries(index):
    with open(index, "rb") as f:
        version = pickle.load(f)
        stamp, overloads = pickle.loads(f.read())
    return version, stamp, overloads


def _cross(index):
    """Swap the data files of the index's two entries, as a lost race leaves them."""
    version, stamp, overloads = _entries(index)
    (a, name_a), (b, name_b) = overloads.items()
    with open(index, "wb") as f:
        pickle.dump(version, f, protocol=-1)
        f.write(pickle.dumps((stamp, {a: name_b, b: name_a}), protocol=-1))


def test_a_crossed_entry_is_compiled_again(tmp_path):
    """An index pointing the int64 kernel at the float64 one's code (and back) would
    return 2.0 for plus_one(1); a load that checks the signature compiles anew."""
    (tmp_path / "kernel.py").write_text(KERNEL)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def call():
        return subprocess.run([sys.executable, "-c", CALL, str(tmp_path)], env=env,
                              capture_output=True, text=True, check=True).stdout.split()

    assert call() == ["2", "2.5"]
    [index] = (tmp_path / "cache").rglob("*.nbi")
    _cross(index)
    assert call() == ["2", "2.5"]
    names = list(_entries(index)[2].values())  # saved anew, a data file each
    assert len(names) == 2 and len(set(names)) == 2
    assert call() == ["2", "2.5"]


# Whether Numba's cache is locked in a new process, after an import
LOCKED_AFTER = """
import sys, importlib
from numba.core.caching import IndexDataCacheFile
importlib.import_module(sys.argv[1])
print(getattr(IndexDataCacheFile.save, "bedload_lock", False))
"""


def _locked_after(module: str) -> str:
    return subprocess.run([sys.executable, "-c", LOCKED_AFTER, module], capture_output=True,
                          text=True, check=True).stdout.strip()


def test_the_package_patches_nothing_until_a_kernel_module_loads():
    """Importing bedload or bedload.native leaves Numba as it is; each module that
    defines kernels locks the cache before any of them can be compiled or loaded."""
    assert _locked_after("bedload.native") == "False"
    assert _locked_after("bedload") == "False"
    for module in ("bedload.native.kernel", "bedload.native.neighbours",
                   "bedload.native.rng"):
        assert _locked_after(module) == "True", module


def test_the_serial_and_threaded_builds_have_cache_entries_of_their_own():
    """Both builds of the stepping loops are compiled from one source (jit.twin); Numba
    keys its on-disk cache by the function's name, so each is saved and loaded under its
    own index, and the threaded one alone is compiled parallel."""
    from numba.core.caching import FunctionCache

    from bedload.native import kernel

    for serial, threaded in ((kernel._steps, kernel.steps_parallel),
                             (kernel.advance, kernel.advance_parallel)):
        assert isinstance(serial._cache, FunctionCache)
        assert isinstance(threaded._cache, FunctionCache)
        names = [d._cache._cache_file._index_name for d in (serial, threaded)]
        assert names[0] != names[1], names
        assert threaded.py_func.__code__ is serial.py_func.__code__
    assert kernel.steps_parallel.targetoptions.get("parallel") is True
    assert not kernel._steps.targetoptions.get("parallel", False)
