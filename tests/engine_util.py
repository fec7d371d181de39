"""Helpers of the engine tests (real YADE and LIGGGHTS, Debian packages).

A test that needs an engine calls `need(name)` (or takes the `yade`, `liggghts` or
`engine` fixture): with CI=true a missing engine FAILS the test, since CI installs the
engines (`make engines`) and a skip would hide a broken setup; elsewhere it skips with
the reason.
"""

from __future__ import annotations

import os
import shutil

import pytest

from bedload import Scene
from bedload.engines import liggghts as liggghts_module
from bedload.engines import yade as yade_module
from bedload.errors import EngineError

ENGINES = ("yade", "liggghts")

# the small bed of the engine runs: quick, and packed through contacts by t = 0
SMALL_BED = {"bed.columns": 3, "bed.layers": 3, "time.dt": 2e-6, "time.packing": 0.02,
             "time.duration": 0.01, "output.every": 1e-3, "output.contacts": True}


def missing(name: str) -> str | None:
    """Why engine `name` cannot run here, or None."""
    try:
        (yade_module if name == "yade" else liggghts_module).command(1)
    except EngineError as exc:
        return str(exc)
    return None


def need(name: str, mpirun: bool = False):
    why = missing(name)
    if why is None and mpirun and shutil.which("mpirun") is None:
        why = "mpirun not found (Debian package openmpi-bin)"
    if why is None:
        return
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true but {name} cannot run: {why}")
    pytest.skip(f"{name} cannot run: {why}")


def small_bed(**dotted) -> Scene:
    return Scene().replace(**dict(SMALL_BED, **dotted))


@pytest.fixture
def yade():
    need("yade")
    return "yade"


@pytest.fixture
def liggghts():
    need("liggghts")
    return "liggghts"


@pytest.fixture(params=ENGINES)
def engine(request):
    need(request.param)
    return request.param
