"""The bed's preparation (docs/model.md, "Bed and packing"): the lattice against a
deposition of the same grains, packed natively in still water.

* A deposition of the paper's bed is measurably less ordered than the lattice bed.
* A deposition comes to rest within the least packing the scene check allows.
* The same seed gives the same deposition, grain for grain; another seed another one.

Run as a script (`PYTHONPATH=tests python tests/verification/test_bed_preparation.py`,
some minutes), it packs the
survey of docs/model.md (beds of 4 to 28 layers, 5 and 10 columns, a width of 5.5 d,
no friction, no fluid; seeds 1-3) and prints, for each, when it came to rest against the
least packing, and its measures (bedload.analysis.bed).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import bedload
from bedload.analysis import bed
from bedload.placement import deposition_column, initial_bodies
from bedload.constants import DEPOSITION_SETTLE
from bedload.geometry import close_pairs
from support.scenes import D, paper_scene

STILL = {"fluid.shields": 0.0, "turbulence.enabled": False, "time.duration": 0.0,
         "output.every": 1e-3}


def still_bed(preparation: str, **keys) -> bedload.Scene:
    """The paper's bed in still water, packed only; a deposition for its least packing
    (rounded up to the ms), the lattice for the shipped scenes' 0.3 s."""
    if preparation == "lattice":
        return paper_scene(**{**STILL, **keys})
    rained = {**STILL, **keys, "bed.preparation": "deposition"}
    least = paper_scene(**rained, **{"time.packing": 1e3}).deposition_packing
    return paper_scene(**rained, **{"time.packing": math.ceil(least * 1e3) / 1e3})


@pytest.fixture(scope="module")
def paper_beds(run_scene_session):
    """The paper's bed with seed 3, as a lattice and as a deposition."""
    return {p: run_scene_session(still_bed(p, **{"run.seed": 3}))
            for p in ("lattice", "deposition")}


def test_a_deposition_is_less_ordered_than_the_lattice(paper_beds):
    """The lattice bed packs as a crystal (mean |psi_6| 1.000, every loose grain at 0.9
    or more); the deposition of seed 3 does not: mean |psi_6| 0.846, 70 % of its grains
    crystalline, fewer contacts (4.55 against 5.10 a grain) and a looser bulk (0.865
    against 0.905). Not every deposition of a 5-wide bed escapes the crystal: seed 2's
    packs as one (the survey of this module, docs/model.md)."""
    lattice, rained = (bed.measure_result(paper_beds[p]).record
                       for p in ("lattice", "deposition"))
    assert rained["preparation"] == "deposition" and lattice["preparation"] == "lattice"
    assert lattice["psi6_mean"] > 0.999 and lattice["crystalline_fraction"] == 1.0
    assert rained["psi6_mean"] < lattice["psi6_mean"] - 0.1
    assert rained["crystalline_fraction"] < 0.8
    assert rained["coordination"] < lattice["coordination"] - 0.3
    assert rained["solid_fraction_bulk"] < lattice["solid_fraction_bulk"] - 0.02


def test_a_deposition_on_a_bottom_of_random_heights_escapes_the_crystal(run_scene_session):
    """On a fixed row raised at random (bed.fixed_heights = "random") every seed's
    deposition of the paper's bed is disordered: mean |psi_6| 0.848, 0.667, 0.584 and
    30, 22, 7 % of its grains crystalline (seeds 1-3), where the level row's give 0.932,
    1.000, 0.846. The lattice on the same bottom still packs nearly a crystal (0.957,
    0.910, 0.906): its rows are laid before the bottom can disturb them."""
    for seed in (1, 2, 3):
        keys = {"run.seed": seed, "bed.fixed_heights": "random"}
        result = run_scene_session(still_bed("deposition", **keys))
        rained = bed.measure_result(result).record
        assert result.meta["packing"]["at_rest"], seed
        assert rained["psi6_mean"] < 0.9 and rained["crystalline_fraction"] < 0.4, seed


def test_a_bottom_of_random_heights_is_a_random_multiple_of_d_over_12():
    scene = still_bed("deposition", **{"bed.fixed_heights": "random"})
    b, level = initial_bodies(scene), initial_bodies(still_bed("deposition"))
    lift = (b.y[b.fixed] - 0.5 * D) / (D / 12)
    assert np.allclose(lift, np.round(lift)) and lift.min() >= 0 and lift.max() <= 11
    assert len(set(np.round(lift))) > 1 and np.array_equal(b.x[b.fixed], level.x[level.fixed])
    low, _ = deposition_column(scene)
    assert low >= b.y[b.fixed].max() + D  # the column starts clear of the highest
    assert not len(close_pairs(b.x, b.y, scene.width, D * (1 - 1e-9)))


def test_a_deposition_comes_to_rest_within_its_least_packing(paper_beds):
    """The paper's bed rained from a column 42 d tall, packed for the least time the
    scene check allows (0.974 s): at rest by 0.57 s."""
    result = paper_beds["deposition"]
    assert result.meta["packing"]["at_rest"]
    assert bed.rest_time(result) < result.scene.time.packing


def test_the_same_seed_gives_the_same_deposition():
    scene = still_bed("deposition")
    a, b = initial_bodies(scene), initial_bodies(scene)
    other = initial_bodies(scene.replace(**{"run.seed": 2}))
    lattice = initial_bodies(still_bed("lattice"))
    for name in ("x", "y", "fixed"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.x, other.x)
    assert np.array_equal(a.x[a.fixed], lattice.x[lattice.fixed])  # the same fixed row
    loose = ~a.fixed
    assert loose.sum() == scene.n_loose and (a.x >= 0).all() and (a.x < scene.width).all()
    low, high = deposition_column(scene)
    assert (a.y[loose] >= low).all() and (a.y[loose] <= high).all()
    assert a.y[loose].max() - a.y[loose].min() > 0.9 * (high - low)  # the column is used
    assert not len(close_pairs(a.x, a.y, scene.width, D * (1 - 1e-9)))  # none overlap


# -- the survey of docs/model.md (run this file as a script) ------------------------------
SURVEY = (
    [("deposition", {"bed.layers": n}) for n in (4, 8, 14, 28)]
    + [("deposition", {"bed.columns": 10}),
       ("deposition", {"domain.width": 5.5 * D}),
       ("deposition", {"contact.mu": 0.0}),
       ("deposition", {"fluid.enabled": False, "turbulence.enabled": False, "bed.layers": 4}),
       ("deposition", {"fluid.enabled": False, "turbulence.enabled": False}),
       ("deposition", {"bed.fixed_heights": "random"}),
       ("lattice", {}), ("lattice", {"domain.width": 5.5 * D}),
       ("lattice", {"bed.fixed_heights": "random"})])
SEEDS = (1, 2, 3)
MEASURES = ("psi6_mean", "crystalline_fraction", "coordination", "solid_fraction_bulk",
            "roughness_d", "exposure_mean")


def survey(out: Path):
    """Each bed of SURVEY with each seed: when it came to rest, and after its fall how
    many sqrt(d/g) it took (what DEPOSITION_SETTLE must cover), its least packing, its
    measures."""
    print("preparation keys seed | rest (s) settling (sqrt(d/g)) least packing (s) | "
          + " ".join(MEASURES))
    for preparation, keys in SURVEY:
        for seed in SEEDS:
            scene = still_bed(preparation, **keys, **{"run.seed": seed})
            result = bedload.run(scene, out=out / f"{preparation}-{len(list(out.iterdir()))}")
            record = bed.measure_result(result).record
            rest, settling = record["rest_time_s"], "-"
            if preparation == "deposition":
                unit = math.sqrt(D / scene.run.gravity)
                fall = scene.deposition_packing - DEPOSITION_SETTLE * unit
                settling = f"{(rest - fall) / unit:.1f}"
            shown = ",".join(f"{k}={v}" for k, v in keys.items()) or "paper"
            print(f"{preparation} {shown} {seed} | {rest:.3f} {settling} "
                  f"{scene.time.packing:.3f} | "
                  + " ".join(f"{record[m]:.3f}" for m in MEASURES), flush=True)


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as where:
        survey(Path(where))
