"""How the native kernels are compiled: Numba's flags and threading layer, in one place.

Every kernel is a module-level function compiled in nopython mode and kept in Numba's
on-disk cache beside its source (`cache`), so that a later process loads it instead of
compiling it again. No kernel uses fastmath: it would let the compiler reorder sums and
the results would no longer be bit-identical between builds.

The stepping loops have two builds from one source, serial and threaded (`twin`); each
is cached under its own name.
"""

from __future__ import annotations

import types

import numba

from .cache import lock_numba_cache

# every module of kernels imports this one before its first kernel: the cache is locked
# against processes that compile at the same time before any kernel is compiled or loaded
lock_numba_cache()

FLAGS = dict(cache=True)
# the stepping loops: a division by zero gives inf or NaN instead of raising, which
# would cost a test per division; the NaN bound of the grain pass catches what follows
STEPPING = dict(FLAGS, error_model="numpy")
PARALLEL = dict(STEPPING, parallel=True)
# OpenMP first: with the TBB build these machines carry, a second thread gained almost
# nothing on a bed of thousands of grains; with OpenMP it nearly halves the time there
# (README, "Speed")
THREADING_LAYERS = ["omp", "tbb", "workqueue"]

kernel = numba.njit(**FLAGS)
# a helper of the stepping loops, compiled into them as if written there
inline = numba.njit(**FLAGS, inline="always")
# a stepping loop: serial, and threaded over its `prange` loops
stepping = numba.njit(**STEPPING)
stepping_parallel = numba.njit(**PARALLEL)


def twin(func, name: str, **replaced):
    """The same code under another name, with some of its globals replaced (the
    functions it calls): Numba's on-disk cache is keyed by the function's name, and the
    serial and threaded builds must not share an entry."""
    copy = types.FunctionType(func.__code__, {**func.__globals__, **replaced}, name,
                              func.__defaults__, func.__closure__)
    copy.__qualname__ = name
    return copy


def use_threads(threads: int) -> None:
    """Run the threaded build on `threads` threads. Numba picks its threading layer when
    it first starts threads, so the priority is set here, before it does."""
    numba.config.THREADING_LAYER_PRIORITY = THREADING_LAYERS
    numba.set_num_threads(threads)
