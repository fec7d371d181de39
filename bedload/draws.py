"""The counter-based generator of the turbulence: draw k of grain i is a pure function
of (seed, i, k), splitmix64's finaliser of a counter, then Box-Muller. Its constants and
the run's key live here, in plain Python: the native kernel (bedload.native.rng), the
generated YADE script and LIGGGHTS' fluid fix implement the same draws, each in its own
language (the generated files run without bedload), and the engines need the key
without the kernel. The kernel imports the constants and the YADE script is rendered
with them; the fix's C++ source is compiled once, not rendered, so it spells them out
and a test holds them to these.
"""

GOLDEN = 0x9E3779B97F4A7C15  # 2^64 / phi: the splitmix64 increment
STREAM = 0xD1B54A32D192ED03  # an odd multiplier that separates the grains' streams
MIX_1, MIX_2 = 0xBF58476D1CE4E5B9, 0x94D049BB133111EB  # splitmix64's finaliser
_MASK = (1 << 64) - 1


def seed_key(seed: int) -> int:
    """The run's key: the seed mixed once, so nearby seeds share no draws."""
    z = (seed * GOLDEN + GOLDEN) & _MASK
    z = ((z ^ (z >> 30)) * MIX_1) & _MASK
    z = ((z ^ (z >> 27)) * MIX_2) & _MASK
    return z ^ (z >> 31)
