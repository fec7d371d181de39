"""Engine checks of the tests. A test that needs an engine calls `need(name)`: with CI=true
a missing engine FAILS the test, since CI installs the engines (`make engines`) and a skip
would hide a broken setup; elsewhere it skips with the reason."""

from __future__ import annotations

import os
import shutil

import pytest

from bedload.engines import fluidfix, liggghts, process, yade
from bedload.errors import EngineError


def missing(name: str) -> str | None:
    """Why engine `name` cannot run here, or None. It checks the programs a run starts
    (YADE's interpreter and library; LIGGGHTS' own binary and the launcher with the fluid
    fix, already built) and builds nothing."""
    try:
        if name == yade.NAME:
            yade.command(1)
        else:
            process.require(liggghts.BINARY, liggghts.PACKAGE, "LIGGGHTS")
            fluidfix.launcher(build=False)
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
