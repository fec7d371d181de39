"""Counter-based normal deviates (bedload.draws): draw k of grain i is a pure function of
(seed, i, k).

The kernel draws its turbulence from it. Each grain keeps its own draw counter, so the
draws do not depend on the order grains are visited in: the same scene and seed give
bit-identical results serially and on any number of threads, and a checkpoint holds
the generator exactly (the counters). The mixing function is splitmix64's finaliser,
the standard way to turn a counter into 64 well-distributed bits.
"""

import math

from numba import uint64

from ..draws import GOLDEN, MIX_1, MIX_2, STREAM
from .jit import kernel


@kernel
def _mix(z):
    z = (z ^ (z >> uint64(30))) * uint64(MIX_1)
    z = (z ^ (z >> uint64(27))) * uint64(MIX_2)
    return z ^ (z >> uint64(31))


@kernel
def _uniform(key, grain, k):
    """A double in (0, 1) from the top 53 bits of mix(key + grain STREAM + k GOLDEN)."""
    z = _mix(key + uint64(grain) * uint64(STREAM) + uint64(k) * uint64(GOLDEN))
    return ((z >> uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@kernel
def normal_pair(key, grain, counter):
    """Draw `counter` of `grain`: two independent standard normals (Box-Muller)."""
    radius = math.sqrt(-2.0 * math.log(_uniform(key, grain, 2 * counter)))
    angle = 2.0 * math.pi * _uniform(key, grain, 2 * counter + 1)
    return radius * math.cos(angle), radius * math.sin(angle)
