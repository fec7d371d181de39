"""The per-grain contact counts of the frames (`ncontact`: the contacts of the frame's last
step; `touched`: any contact since the previous frame) equal the native model's on a
packed bed loaded as the same explicit bodies in every code.

The bed is still settling, so contacts open and close from step to step (the test checks
that they do): a count taken one step early or late, or a flag that misses a step,
differs. Both engines integrate the native leapfrog with a law all three codes share (the
engines' no-tension rule, sphere inertia, and no friction: the codes start a contact's
tangential spring differently, which moves grains by 1e-12 m within a few steps, enough
to flip a grazing contact), so over these few steps their positions stay within 1e-10 m
of the native ones. One difference of the laws stays (the equivalence tables'
normal_spring row): the engines count a contact while the grains
overlap, the native model while its incremental spring e_n > 0, which can reach zero a
step before the overlap does. So `ncontact` is compared on the grains where the native
count equals the number of overlapping pairs at the step counted (all but a few, the test
checks); `touched` (any overlap, in all three codes) on every grain.
"""

from __future__ import annotations

import numpy as np
import pytest

import bedload
from bedload.engines import EXTERNAL
from bedload.scene import Body
from support.engines import need
from support.scenes import small_bed

pytestmark = pytest.mark.engine

LAW = {"contact.normal_rule": "clip", "particles.inertia": "sphere", "contact.mu": 0.0}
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
    dt, defaults = bed.time.dt, bedload.Scene()
    # the keys of the bed go back to their defaults: an explicit scene refuses them
    built = {k: getattr(getattr(defaults, k.split(".")[0]), k.split(".")[1])
             for k in ("bed.columns", "bed.layers", "time.packing")}
    return bed.replace(**{**built, "body": bodies, "domain.width": bed.width,
                          "fluid.origin": 0.0, "time.duration": STEPS * dt,
                          "output.every": EVERY * dt})


@pytest.fixture(scope="module")
def native(packed, tmp_path_factory):
    """The native run, and for each frame the grains whose native `ncontact` differs from
    their number of overlapping pairs at the step it counts (the positions after the
    frame's next-to-last step: from the same run with a frame every step, whose frames do
    not change the trajectory)."""
    result = bedload.run(packed, out=tmp_path_factory.mktemp("native") / "run")
    every_step = bedload.run(packed.replace(**{"output.every": packed.time.dt}),
                             out=tmp_path_factory.mktemp("steps") / "run")
    times = sorted(every_step.frames["t"].unique())
    ncontact = counts(result)[0]
    spring_ended = np.zeros(ncontact.shape, dtype=bool)
    for k in range(1, ncontact.shape[0]):
        spring_ended[k] = overlapping(every_step.frame(times[EVERY * k - 1]), packed) \
            != ncontact[k]
    return result, spring_ended


def overlapping(frame, scene):
    """Each grain's number of overlapping partners (pairs of fixed grains excepted)."""
    x, y = frame["x"].to_numpy(), frame["y"].to_numpy()
    fixed = frame["fixed"].to_numpy()
    dx = x[None, :] - x[:, None]
    dx -= scene.width * np.round(dx / scene.width)
    touch = np.hypot(dx, y[None, :] - y[:, None]) < scene.particles.diameter
    touch &= ~(fixed[None, :] & fixed[:, None])
    np.fill_diagonal(touch, False)
    return touch.sum(axis=1)


def counts(result):
    f = result.frames.sort_values(["t", "id"])
    n = result.meta["n_particles"]
    return (f["ncontact"].to_numpy().reshape(-1, n), f["touched"].to_numpy().reshape(-1, n))


def test_the_bed_keeps_changing_its_contacts(native):
    result, spring_ended = native
    ncontact, touched = counts(result)
    assert ncontact.shape == (STEPS // EVERY + 1, 34)
    changed = np.diff(ncontact[1:], axis=0) != 0
    assert (changed & ~spring_ended[2:]).any(axis=1).all()
    assert touched[1:].any(axis=1).all() and (ncontact[1:] > 0).any(axis=1).all()
    assert spring_ended.sum(axis=1).max() <= 4  # a pair or two


@pytest.mark.parametrize("engine", EXTERNAL)
def test_counts_equal_the_native_model(engine, packed, native, tmp_path):
    need(engine)
    reference, spring_ended = native
    result = bedload.run(packed, engine=engine, out=tmp_path / "run")
    ours, theirs = counts(result), counts(reference)
    assert np.array_equal(ours[0][~spring_ended], theirs[0][~spring_ended]), "ncontact"
    assert np.array_equal(ours[1], theirs[1]), "touched"
    positions = np.abs(result.frames["y"].to_numpy() - reference.frames["y"].to_numpy())
    assert positions.max() < 1e-10
