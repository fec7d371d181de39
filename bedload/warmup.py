"""`bedload warmup`: compile the kernel specialisations the usual scenes need into
Numba's on-disk cache, two processes at a time, so later runs start stepping at once.

A specialisation is a combination of the kernel's physics blocks (bedload.blocks); each
scene below is named by the ones it compiles."""

from __future__ import annotations

import math
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from .blocks import kernels
from .crosscheck.variants import ENGINE_EQUIVALENT
from .scene import Body, Scene

_COLLISION = dict(body=[Body(x=0.01, y=0.01, vx=0.1), Body(x=0.0151, y=0.01, vx=-0.1)],
                  **{"domain.width": 0.05})
_NO_FLUID = {"fluid.enabled": False, "turbulence.enabled": False}
# the changes to a small paper bed (or, with bodies, to a pair of grains) whose runs
# compile the specialisations
SCENES = (
    {},  # the paper: packing in still water, then sheared with turbulence
    {"output.collisions": True},
    ENGINE_EQUIVALENT,  # the engines' law (bedload crosscheck); its packing is still water
    _NO_FLUID,  # dry packing
    {**_NO_FLUID, **ENGINE_EQUIVALENT},
    {**_NO_FLUID, "run.gravity": 0.0, **ENGINE_EQUIVALENT, **_COLLISION},
    {**_NO_FLUID, "run.gravity": 0.0, "contact.mu": 0.0, **ENGINE_EQUIVALENT, **_COLLISION},
    # a flume run (bedload.frey2014): no caps, sheared two-way
    {"contact.en_max": math.inf, "contact.es_max": math.inf, "fluid.coupling": "two-way"},
)
SHORT = {"time.duration": 2e-5, "output.every": 1e-5}


def scene(changes) -> Scene:
    """The short run of one entry of SCENES."""
    if "body" in changes:
        return Scene(body=tuple(changes["body"])).replace(
            **SHORT, **{k: v for k, v in changes.items() if k != "body"})
    return Scene().replace(**{"bed.columns": 3, "bed.layers": 2, "time.packing": 2e-5},
                           **SHORT, **changes)


def name(changes) -> str:
    """The specialisations a scene compiles, by their blocks ("then" between stages)."""
    return " then ".join(", ".join(k) or "no block" for k in kernels(scene(changes)))


def _compile(changes) -> float:
    from .engines import run
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        run(scene(changes), out=Path(tmp) / "r")
    return time.perf_counter() - start


def warmup(workers: int = 2):
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return dict(zip(map(name, SCENES), pool.map(_compile, SCENES)))


def main(args):
    for label, seconds in warmup(args.workers).items():
        print(f"{seconds:6.1f} s  {label}")
    return 0
