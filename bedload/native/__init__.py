"""The native model: the Numba kernel (kernel, neighbours, rng, structures), the flags
it is compiled with (jit), the two-way fluid column (fluid_column, coupling) and the run
that drives it (run). jit, which every module of kernels imports before its first one,
locks Numba's on-disk cache against processes that compile at the same time (cache)."""
