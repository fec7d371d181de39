"""Helpers of the tests: scene builders, the tests' own analytic formulas, engine checks.

Verification tests build their scene here, run it through the public `bedload.run` and
check the result against an analytic solution computed in the test itself (never against
the code's earlier output). Shipped scenes are found as users find them
(`bedload.data`).

A test that needs an engine calls `need(name)`: with CI=true a missing engine FAILS the
test, since CI installs the engines (`make engines`) and a skip would hide a broken
setup; elsewhere it skips with the reason.
"""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

from bedload import Scene, load_scene
from bedload.data import scene_path
from bedload.engines import common, fluidfix
from bedload.engines import liggghts as liggghts_module
from bedload.engines import yade as yade_module
from bedload.errors import EngineError

D = 0.005  # m, the paper's grain diameter (Table 1 scenes)
G = 9.81
ENGINES = ("yade", "liggghts")

# the small bed of the engine runs: quick, and packed through contacts by t = 0
SMALL_BED = {"bed.columns": 3, "bed.layers": 3, "time.dt": 2e-6, "time.packing": 0.02,
             "time.duration": 0.01, "output.every": 1e-3, "output.contacts": True}


def shipped(name: str) -> Scene:
    """A scene shipped with the package, by name ("paper_tau0.50")."""
    return load_scene(scene_path(name))


def _set(data: dict, dotted: str, value):
    section, _, key = dotted.partition(".")
    if not key:
        data[section] = value
        return
    data.setdefault(section, {})[key] = value


def explicit_scene(bodies, **dotted) -> Scene:
    """An explicit-body scene with every optional block off unless switched on:
    fluid and turbulence off, gravity 0, a 0.05 m periodic domain. `dotted` keys
    ("contact.eta_n": 8.0, ...) override the base before validation."""
    data = {
        "fluid": {"enabled": False},
        "turbulence": {"enabled": False},
        "run": {"gravity": 0.0},
        "domain": {"width": 0.05},
        "time": {"dt": 1e-7, "duration": 1e-4},
        "output": {"every": 1e-5},
        "body": [dict(b) for b in bodies],
    }
    for k, v in dotted.items():
        _set(data, k, v)
    return Scene.from_dict(data)


def paper_scene(**dotted) -> Scene:
    """The paper's bed (Table 1 constants, 5 columns, 14 loose layers, fixed row)."""
    scene = Scene()
    return scene.replace(**dotted) if dotted else scene


def small_bed(**dotted) -> Scene:
    return Scene().replace(**dict(SMALL_BED, **dotted))


def order_of(dts, errors) -> float:
    """Least-squares slope of log(error) against log(dt)."""
    return float(np.polyfit(np.log(np.asarray(dts)), np.log(np.asarray(errors)), 1)[0])


def frames_of(result, pid):
    f = result.frames
    return f[f["id"] == pid].reset_index(drop=True)


def doubled_velocities(run, out):
    """A copy at `out` of the run directory `run` whose frames carry twice the grains'
    streamwise velocities (positions untouched): a wrong result for a comparison to see."""
    shutil.copytree(run, out)
    for chunk in sorted((out / "frames").glob("*.npz")):
        with np.load(chunk) as z:
            data = {k: z[k] for k in z.files}
        data["vx"] = 2.0 * data["vx"]
        np.savez(chunk, **data)
    return out


def log_law(z, u_star, ks, depth):
    """The tests' own mean flow: (u*/kappa) ln(30 z / k_s) above k_s/30 (zero below),
    the surface value above the depth."""
    z = np.minimum(np.asarray(z, dtype=float), depth)
    z0 = ks / 30.0
    return np.where(z > z0, u_star / 0.4 * np.log(np.maximum(z, z0) / z0), 0.0)


def disk_mean(profile, yc, r, nr=400, nt=2000):
    """Mean of profile(z) over a disk of radius r centred at elevation yc: a 2-D
    quadrature over the disk (Gauss-Legendre in the radius with weight r dr, midpoint
    rule in the angle), independent of bedload.flow.disk_average."""
    x, w = np.polynomial.legendre.leggauss(nr)
    rad = 0.5 * (x + 1.0)
    wr = 0.5 * w * rad
    theta = (np.arange(nt) + 0.5) / nt * 2.0 * np.pi
    z = yc + r * rad[:, None] * np.sin(theta)[None, :]
    return float((profile(z) * wr[:, None]).sum() / nt / 0.5)


def missing(name: str) -> str | None:
    """Why engine `name` cannot run here, or None. It checks the programs a run starts
    (YADE's interpreter and library; LIGGGHTS' own binary and the launcher with the fluid
    fix, already built) and builds nothing."""
    try:
        if name == "yade":
            yade_module.command(1)
        else:
            common.require(liggghts_module.BINARY, liggghts_module.PACKAGE, "LIGGGHTS")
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
