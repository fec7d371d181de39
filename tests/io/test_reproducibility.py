"""Seeded turbulence (docs/model.md, "Fluid"): the same scene and seed give bit-identical
frames; another seed gives other frames."""

from __future__ import annotations

import numpy as np
import pytest

from support.scenes import D, explicit_scene, paper_scene


def grains_on_a_rough_bed(seed):
    """Three grains on a fixed row in a strong turbulent flow: here the seed enters
    only through the turbulence (explicit bodies have no random placement)."""
    fixed = [dict(x=(k + 0.5) * D, y=0.5 * D, fixed=True) for k in range(5)]
    loose = [dict(x=(k + 1.0) * D, y=1.5 * D) for k in range(3)]
    return explicit_scene(fixed + loose, **{
        "fluid.enabled": True, "turbulence.enabled": True, "fluid.shields": 1.0,
        "fluid.origin": 1.3 * D, "run.gravity": 9.81, "run.seed": seed,
        "domain.width": 5 * D, "time.dt": 2e-6, "time.duration": 0.05,
        "output.every": 1e-3})


def frames_equal(a, b):
    assert list(a.columns) == list(b.columns)
    return all(np.array_equal(a[c].to_numpy(), b[c].to_numpy()) for c in a.columns)


def test_same_seed_gives_bit_identical_frames(run_scene):
    first = run_scene(grains_on_a_rough_bed(seed=5)).frames
    second = run_scene(grains_on_a_rough_bed(seed=5)).frames
    assert len(first) and frames_equal(first, second)
    # the turbulence really acted (drag varies from frame to frame)
    loose = first[~first["fixed"]]
    assert loose["fdy"].std() > 0 and np.abs(loose["vx"]).max() > 1e-3


def test_other_seed_gives_other_frames(run_scene):
    a = run_scene(grains_on_a_rough_bed(seed=5)).frames
    b = run_scene(grains_on_a_rough_bed(seed=6)).frames
    assert len(a) == len(b)
    assert not frames_equal(a, b)
    # identical before the first draw acts, then apart
    assert np.array_equal(a[a["t"] == 0]["x"], b[b["t"] == 0]["x"])
    diff = np.abs(a["fdx"].to_numpy() - b["fdx"].to_numpy())
    assert diff.max() > 1e-5


@pytest.mark.parametrize("seed_b", [3, 4], ids=["same-seed", "other-seed"])
def test_bed_scene_with_packing_is_reproducible(run_scene, seed_b):
    """The whole pipeline of a bed scene (jittered lattice, packing, origin, sheared
    run with turbulence) is a function of the seed."""
    def scene(seed):
        return paper_scene(**{"fluid.shields": 1.0, "run.seed": seed, "time.dt": 2e-6,
                              "time.packing": 0.01, "time.duration": 0.01,
                              "output.every": 1e-3})
    a = run_scene(scene(3))
    b = run_scene(scene(seed_b))
    same = frames_equal(a.frames, b.frames) and a.meta["y_origin"] == b.meta["y_origin"]
    assert same == (seed_b == 3)


def test_two_threads_give_the_serial_result_bit_for_bit(run_scene):
    """Forces are summed per grain in a fixed order and each grain draws from its own
    counter, so the thread count cannot change a single bit."""
    scene = paper_scene(**{"fluid.shields": 1.5, "time.dt": 2e-6, "time.packing": 0.02,
                           "time.duration": 0.05, "output.contacts": True,
                           "output.collisions": True})
    serial = run_scene(scene)
    threaded = run_scene(scene, threads=2)
    assert threaded.meta["threads"] == 2
    assert serial.frames["collisions"].sum() > 0
    assert frames_equal(serial.frames, threaded.frames)
    assert frames_equal(serial.contacts, threaded.contacts)


def _advance(model, advance, shares, steps, still):
    """Step a NativeModel's state with one build of the kernel cut into `shares`."""
    status, done, _, _, model.pairs, _ = advance(
        steps, 0.0, model.grains, model.pairs, model.law, model.friction, model.cap_n,
        model.cap_s, model.tally, model.weight, model.fluid_block(still), None if still else model.turb,
        model.collisions, model.bounds, shares)
    return status, done


@pytest.mark.parametrize("shares", [2, 3, 7])
def test_any_cut_into_shares_gives_the_serial_state(shares):
    """The threaded build cuts grains and pairs into shares, one a thread; each adds the
    pairs between shares where a serial pass would, so any number of shares (here on
    at most two threads) leaves every array of a packed, then sheared bed as the serial
    build does."""
    from bedload.native import kernel
    from bedload.native.run import NativeModel
    scene = paper_scene(**{"fluid.shields": 1.5, "time.dt": 2e-6, "time.duration": 0.0,
                           "output.collisions": True})
    packing = NativeModel(scene)
    packing.y_origin = 0.0
    assert _advance(packing, kernel.advance, 1, 20_000, still=True) == (kernel.OK, 20_000)
    packed = packing.state()
    models = []
    for advance, cut in ((kernel.advance, 1), (kernel.advance_parallel, shares)):
        model = NativeModel(scene)
        model.restore({k: np.copy(v) for k, v in packed.items()})
        assert _advance(model, advance, cut, 5000, still=False) == (kernel.OK, 5000)
        models.append(model)
    serial, cut = models
    assert kernel.work_arrays(cut.pairs, cut.n, shares).cross.size > 0
    for a, b in [(serial.grains, cut.grains), (serial.pairs, cut.pairs)]:
        for name, x in a._asdict().items():
            assert np.array_equal(x, getattr(b, name)), name
    assert np.array_equal(serial.collisions.count, cut.collisions.count)
    assert serial.collisions.count.sum() > 0
    assert np.array_equal(serial.tally, cut.tally)  # the caps counted once per step
    assert serial.tally[:, 0].sum() > 0
