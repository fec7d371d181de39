"""`bedload warmup`: compile the kernel specialisations the usual scenes need into
Numba's on-disk cache, two processes at a time, so later runs start stepping at once."""

from __future__ import annotations

import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from .crosscheck.variants import ENGINE_EQUIVALENT
from .scene import Body, Scene

_COLLISION = dict(body=[Body(x=0.01, y=0.01, vx=0.1), Body(x=0.0151, y=0.01, vx=-0.1)],
                  **{"domain.width": 0.05})
_NO_FLUID = {"fluid.enabled": False, "turbulence.enabled": False}
# One scene per combination of blocks (caps, friction, gravity, fluid, turbulence); the
# scenes without caps take the engines' law (ENGINE_EQUIVALENT), as the cross-check does.
SPECIALISATIONS = {
    "paper (packing in still water, then sheared with turbulence)": {},
    "sheared without turbulence": {"turbulence.enabled": False},
    "paper, counting contact starts": {"output.collisions": True},
    # its packing stage is also the kernel of still water without caps
    "engine-equivalent, sheared (no caps; bedload crosscheck)": ENGINE_EQUIVALENT,
    "dry packing": _NO_FLUID,
    "dry packing without caps": {**_NO_FLUID, **ENGINE_EQUIVALENT},
    "collision": {**_NO_FLUID, "run.gravity": 0.0, **ENGINE_EQUIVALENT, **_COLLISION},
    "frictionless collision": {**_NO_FLUID, "run.gravity": 0.0, "contact.mu": 0.0,
                               **ENGINE_EQUIVALENT, **_COLLISION},
}


def _compile(changes) -> float:
    from .engines import run
    start = time.perf_counter()
    short = {"time.duration": 2e-5, "output.every": 1e-5}
    if "body" in changes:
        scene = Scene(body=tuple(changes["body"])).replace(
            **short, **{k: v for k, v in changes.items() if k != "body"})
    else:
        scene = Scene().replace(**{"bed.columns": 3, "bed.layers": 2, "time.packing": 2e-5},
                                **short, **changes)
    with tempfile.TemporaryDirectory() as tmp:
        run(scene, out=Path(tmp) / "r")
    return time.perf_counter() - start


def warmup(workers: int = 2):
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return dict(zip(SPECIALISATIONS, pool.map(_compile, SPECIALISATIONS.values())))


def main(args):
    for name, seconds in warmup(args.workers).items():
        print(f"{seconds:6.1f} s  {name}")
    return 0
