"""LIGGGHTS' two routes for the fluid forcing agree: the compiled fix (bedload-liggghts,
route "fix") and the plain deck for stock liggghts (route "deck"), generated side by side
for the same scene.

While the bed packs in still water both evaluate the same drag formula, so the packing
is the same to the last bit (the frames' fdx, fdy differ: the fix saves the drag its last
step applied, as the native model, the deck the drag of the saved state). In the sheared run the deck's flow is a piecewise-linear fit
of the fix's table, within RTOL |U| + ATOL_VELOCITY u* (its equivalence row), sampled
one step late: a grain's velocity follows a flow error of at most dU, so the two
trajectories part by no more than dU * t.
"""

from __future__ import annotations

import numpy as np
import pytest

import bedload
from bedload.engines import fluidfix, liggghts
from bedload.flow import FlowTable, U_E
from support.engines import need
from support.scenes import small_bed

pytestmark = pytest.mark.engine

SCENE = {"contact.normal_rule": "clip", "particles.inertia": "sphere",
         "turbulence.enabled": False}


@pytest.fixture(scope="module")
def routes(tmp_path_factory):
    need("liggghts")
    scene = small_bed(**SCENE)
    return scene, {route: bedload.run(scene, engine="liggghts", route=route,
                                      out=tmp_path_factory.mktemp(route) / "run")
                   for route in liggghts.ROUTES}


def test_each_route_runs_its_own_deck(routes):
    _, runs = routes
    assert runs["fix"].meta["route"] == "fix" and runs["deck"].meta["route"] == "deck"
    assert any(fluidfix.NAME in part for part in runs["fix"].meta["command"])
    assert not any(fluidfix.NAME in part for part in runs["deck"].meta["command"])


def test_packing_is_the_same(routes):
    _, runs = routes
    a, b = runs["fix"].frames, runs["deck"].frames
    packing = (a["t"] <= 0.0).to_numpy()
    for c in ("x_unwrapped", "y", "vx", "vy", "omega"):
        assert np.array_equal(a[c].to_numpy()[packing], b[c].to_numpy()[packing]), c
    assert runs["fix"].meta["y_origin"] == runs["deck"].meta["y_origin"]


def test_sheared_run_parts_within_the_fit_tolerance(routes):
    scene, runs = routes
    table = FlowTable(scene)
    du = (liggghts.RTOL * np.abs(table.table[:, U_E]).max()
          + liggghts.ATOL_VELOCITY * table.u_star)
    a, b = runs["fix"].frames, runs["deck"].frames
    t = a["t"].to_numpy()
    apart = np.hypot(a["x_unwrapped"].to_numpy() - b["x_unwrapped"].to_numpy(),
                     a["y"].to_numpy() - b["y"].to_numpy())
    sheared = t > 0
    assert apart[sheared].max() > 0.0  # the fit is not the table
    assert np.all(apart[sheared] <= du * t[sheared])


def test_fix_route_runs_the_same_on_two_ranks(tmp_path):
    """The fix draws the native counter-based normals: the turbulence, and so the first
    sheared frames, do not depend on the decomposition."""
    need("liggghts", mpirun=True)
    scene = small_bed(**{**SCENE, "turbulence.enabled": True, "bed.columns": 6,
                         "time.duration": 0.002})
    one = bedload.run(scene, engine="liggghts", out=tmp_path / "np1")
    two = bedload.run(scene, engine="liggghts", out=tmp_path / "np2", mpi=2)
    a, b = one.frame(0.001), two.frame(0.001)
    # the ranks sum a grain's contact forces in another order: rounding, not physics
    assert np.abs(a["y"].to_numpy() - b["y"].to_numpy()).max() < 1e-9
    assert np.abs(a["fdx"].to_numpy() - b["fdx"].to_numpy()).max() < 1e-9
