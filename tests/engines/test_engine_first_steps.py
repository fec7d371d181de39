"""The first steps of a scene that starts moving in a flow: the engines apply the fluid
force from the very first step, at the native model's point of the step (positions at
t, velocities at t - dt/2), so their first frames equal the native model's.

Tolerances from the equivalence tables: drag, flow and (with the same generator)
turbulence are exact in YADE and in LIGGGHTS' fluid fix, and both integrate the native
leapfrog, so positions and fluid forces agree to round-off (1e-12 relative here; they
come out identical). LIGGGHTS saves velocities at t, the native model at t - dt/2: its
velocity is the mean of two native frames (velocity Verlet's two half kicks).
"""

from __future__ import annotations

import numpy as np
import pytest

import bedload
from support.engines import need
from support.scenes import D, explicit_scene

pytestmark = pytest.mark.engine

STEPS = 12
DT = 2e-6


def moving_grains(turbulence: bool):
    """Two grains thrown through a log-law flow (u* = 0.05 m/s), one of them buried
    below the zero-velocity level, a frame every step."""
    bodies = [dict(x=0.01, y=0.02, vx=0.3, vy=-0.1), dict(x=0.03, y=0.2 * D, vx=-0.05, vy=0.2)]
    return explicit_scene(bodies, **{
        "fluid.enabled": True, "fluid.shear_velocity": 0.05, "fluid.origin": 0.0,
        "turbulence.enabled": turbulence, "contact.normal_rule": "clip",
        "particles.inertia": "sphere", "run.gravity": 9.81, "time.dt": DT,
        "time.duration": STEPS * DT, "output.every": DT})


def columns(result, names):
    f = result.frames.sort_values(["t", "id"])
    return {c: f[c].to_numpy().reshape(-1, result.meta["n_particles"]) for c in names}


def close(a, b, rel=1e-12):
    scale = max(np.abs(b).max(), 1e-300)
    return np.abs(a - b).max() <= rel * scale


@pytest.fixture(scope="module", params=[False, True], ids=["mean-flow", "turbulent"])
def scene_and_native(request, tmp_path_factory):
    scene = moving_grains(request.param)
    return scene, bedload.run(scene, out=tmp_path_factory.mktemp("native") / "run")


def test_native_drags_from_the_first_step(scene_and_native):
    _, native = scene_and_native
    n = columns(native, ["fdx"])
    assert np.all(n["fdx"][1] != 0.0)  # the frame after step 1 holds step 1's drag


@pytest.mark.parametrize("engine", ["yade", "liggghts"])
def test_first_frames_equal_the_native_model(engine, scene_and_native, tmp_path):
    need(engine)
    scene, native = scene_and_native
    result = bedload.run(scene, engine=engine, out=tmp_path / "run")
    names = ["x_unwrapped", "y", "vx", "vy", "fdx", "fdy"]
    a, b = columns(result, names), columns(native, names)
    assert a["y"].shape == (STEPS + 1, 2)
    for c in ("x_unwrapped", "y", "fdx", "fdy"):
        assert close(a[c], b[c]), c
    for c in ("vx", "vy"):
        if engine == "yade":  # the leapfrog's half-step velocities, as native
            assert close(a[c], b[c]), c
        else:  # at t: the mean of the half steps before and after
            assert close(a[c][:-1][1:], 0.5 * (b[c][1:-1] + b[c][2:])), c
