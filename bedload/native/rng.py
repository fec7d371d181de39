"""A seeded xoshiro256** generator whose whole state is one uint64 array.

The kernel draws its turbulence from it; keeping the state in an array (rather than
Numba's hidden global generator) makes runs bit-reproducible and lets a checkpoint
hold the generator exactly.
"""

import math

import numpy as np
from numba import njit, uint64

_MASK = (1 << 64) - 1


def seed_state(seed: int) -> np.ndarray:
    """Four words from splitmix64(seed), never all zero."""
    out, z = [], seed & _MASK
    for _ in range(4):
        z = (z + 0x9E3779B97F4A7C15) & _MASK
        w = z
        w = ((w ^ (w >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        w = ((w ^ (w >> 27)) * 0x94D049BB133111EB) & _MASK
        out.append(w ^ (w >> 31))
    return np.array(out, dtype=np.uint64)


@njit(cache=True)
def _rotl(x, k):
    return (x << uint64(k)) | (x >> uint64(64 - k))


@njit(cache=True)
def next_uniform(s):
    """A double in (0, 1) from the top 53 bits; advances the state s in place."""
    result = _rotl(s[1] * uint64(5), 7) * uint64(9)
    t = s[1] << uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return ((result >> uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def next_normal_pair(s):
    """Two independent standard normals (Box-Muller)."""
    radius = math.sqrt(-2.0 * math.log(next_uniform(s)))
    angle = 2.0 * math.pi * next_uniform(s)
    return radius * math.cos(angle), radius * math.sin(angle)
