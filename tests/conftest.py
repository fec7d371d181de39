"""Shared helpers of the physics verification tests (DESIGN.md 7).

Every verification test builds its scene here and runs it through the public
`bedload.run` into pytest's tmp_path, then checks the result against an analytic
solution computed in the test itself (never against the code's earlier output).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import bedload
from bedload import Scene

D = 0.005  # m, the paper's grain diameter (Table 1 scenes)
G = 9.81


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


@pytest.fixture
def run_scene(tmp_path):
    """run_scene(scene, **kw) -> Result, each call in a fresh directory of tmp_path;
    run_scene.last is the directory of the latest call (also when it raised)."""
    counter = itertools.count()

    def _run(scene, **kw):
        _run.last = tmp_path / f"run{next(counter):04d}"
        return bedload.run(scene, out=_run.last, **kw)

    _run.last = None
    return _run


@pytest.fixture(scope="session")
def run_scene_session(tmp_path_factory):
    """As run_scene, for session-scoped fixtures that share an expensive run."""
    counter = itertools.count()

    def _run(scene, **kw):
        out = tmp_path_factory.mktemp("shared") / f"run{next(counter):04d}"
        return bedload.run(scene, out=out, **kw)

    return _run




def order_of(dts, errors) -> float:
    """Least-squares slope of log(error) against log(dt)."""
    return float(np.polyfit(np.log(np.asarray(dts)), np.log(np.asarray(errors)), 1)[0])


def frames_of(result, pid):
    f = result.frames
    return f[f["id"] == pid].reset_index(drop=True)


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
