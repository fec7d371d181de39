"""The per-grain contact counts of the frames (`ncontact`: the contacts of the frame's last
step; `touched`: any contact since the previous frame) equal the native model's on a
packed bed loaded as the same explicit bodies in every code.

The bed is still settling, so contacts open and close from step to step (the test checks
that they do): a count taken one step early or late, or a flag that misses a step,
differs. Both engines integrate the native leapfrog with the shared law (the engines'
no-tension rule, sphere inertia), so over these few steps their positions stay within
1e-11 m of the native ones, far inside the overlaps that decide the counts.
"""

from __future__ import annotations

import numpy as np
import pytest

import bedload
from bedload.scene import Body
from helpers import ENGINES, need, small_bed

pytestmark = pytest.mark.engine

LAW = {"contact.normal_rule": "clip", "particles.inertia": "sphere"}
STEPS, EVERY = 12, 2


@pytest.fixture(scope="module")
def packed(tmp_path_factory):
    """A 5 x 6 bed packed natively in still water, as explicit bodies at rest."""
    bed = small_bed(**LAW, **{"bed.columns": 5, "bed.layers": 6, "time.packing": 0.15,
                              "time.duration": 0.0, "fluid.shields": 0.0,
                              "turbulence.enabled": False, "output.contacts": False})
    frames = bedload.run(bed, out=tmp_path_factory.mktemp("pack") / "run").frames
    last = frames[frames["t"] == frames["t"].max()].sort_values("id")
    bodies = [Body(x=float(x), y=float(y), fixed=bool(f))
              for x, y, f in zip(last["x_unwrapped"], last["y"], last["fixed"])]
    dt = bed.time.dt
    return bed.replace(**{"body": bodies, "domain.width": bed.width, "fluid.origin": 0.0,
                          "time.packing": 0.0, "time.duration": STEPS * dt,
                          "output.every": EVERY * dt})


@pytest.fixture(scope="module")
def native(packed, tmp_path_factory):
    return bedload.run(packed, out=tmp_path_factory.mktemp("native") / "run")


def counts(result):
    f = result.frames.sort_values(["t", "id"])
    n = result.meta["n_particles"]
    return (f["ncontact"].to_numpy().reshape(-1, n), f["touched"].to_numpy().reshape(-1, n))


def test_the_bed_keeps_changing_its_contacts(native):
    ncontact, touched = counts(native)
    assert ncontact.shape == (STEPS // EVERY + 1, 34)
    assert (np.diff(ncontact[1:], axis=0) != 0).any(axis=1).all()
    assert touched[1:].any(axis=1).all() and (ncontact[1:] > 0).any(axis=1).all()


@pytest.mark.parametrize("engine", ENGINES)
def test_counts_equal_the_native_model(engine, packed, native, tmp_path):
    need(engine)
    result = bedload.run(packed, engine=engine, out=tmp_path / "run")
    ours, theirs = counts(result), counts(native)
    assert np.array_equal(ours[0], theirs[0]), "ncontact"
    assert np.array_equal(ours[1], theirs[1]), "touched"
    positions = np.abs(result.frames["y"].to_numpy() - native.frames["y"].to_numpy())
    assert positions.max() < 1e-10
