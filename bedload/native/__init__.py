"""The native model: the Numba kernel (kernel, neighbours, rng, structures) and the run
that drives it (run). Importing any part of it first locks Numba's on-disk cache against
processes that compile at the same time (cache)."""

from .cache import lock_numba_cache

lock_numba_cache()
