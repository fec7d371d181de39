"""The native model: the Numba kernel (kernel, neighbours, rng, structures), the flags
it is compiled with (jit) and the run that drives it (run). Each module that defines
kernels locks Numba's on-disk cache against processes that compile at the same time
(cache) before its first kernel."""
