"""The suites' scenes built from a user's scene (`bedload crosscheck --scene`,
bedload.crosscheck.setup), without running any: what follows the scene, what the suites
keep, which suites a scene skips, and what the summary says of skipped suites."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from bedload import Scene
from bedload.crosscheck import (contact_forces, forcing, impacts, output, packing, runner,
                                setup, sheared, stiffness)
from bedload.crosscheck.context import Context
from bedload.crosscheck.tolerances import load
from bedload.crosscheck.variants import engine_equivalent
from bedload.stability import verdict

GRAINS = Scene().replace(**{
    "particles.diameter": 0.002, "particles.density": 2500.0, "bed.layers": 3,
    "contact.kn": 2e6, "contact.ks": 2.5e5, "contact.eta_n": 1.0, "contact.eta_s": 0.5,
    "contact.mu": 0.3, "fluid.shields": 0.8})
DRY = GRAINS.replace(**{"fluid.enabled": False, "turbulence.enabled": False})
BODIES = Scene.from_dict({"fluid": {"enabled": False}, "turbulence": {"enabled": False},
                          "run": {"gravity": 0.0}, "domain": {"width": 0.05},
                          "time": {"dt": 1e-8, "duration": 1e-4},
                          "body": [dict(x=0.01, y=0.01, vx=0.1), dict(x=0.02, y=0.01)]})


def test_the_paper_steps_are_the_suites_own():
    assert impacts.impact_dt(None) == impacts.DT
    assert forcing.forcing_dt(None) == forcing.DT
    assert packing.bed_scene(True).time.dt == packing.DT
    assert sheared.case_scene(True).time.dt == sheared.DT
    assert stiffness.map_scene(stiffness.COLUMNS_QUICK[1], 0.5).contact.kn == stiffness.KN


def test_the_impacts_follow_the_scene():
    planned_scenes = impacts.scenes(True, GRAINS)
    assert [n for n, _, _ in impacts.batches(GRAINS)] == ["batch-mu0.3", "batch-mu0.1"]
    scene, tested = planned_scenes["batch-mu0.3"].scene, planned_scenes["batch-mu0.3"].impacts
    c = scene.contact
    assert (scene.particles.diameter, scene.particles.density) == (0.002, 2500.0)
    assert (c.kn, c.ks, c.eta_n, c.eta_s, c.mu) == (2e6, 2.5e5, 1.0, 0.5, 0.3)
    assert math.isinf(c.en_max) and not scene.fluid_on and scene.run.gravity == 0
    # the step keeps Table 1's omega_0 dt of the pair
    assert impacts.dry_pair_omega(scene) * scene.time.dt == pytest.approx(
        impacts.dry_pair_omega(setup.TABLE1) * impacts.DT, rel=1e-12)
    # the spins are the scene's grain's: R w / v_n as named
    spin = next(u for u in tested if u.test == "spin")
    assert spin.w_g * 0.001 / spin.vn == pytest.approx(float(spin.case.split("=")[1]))
    # a scene with the low friction already has no second sweep; one without friction
    # no sliding impacts
    assert [n for n, _, _ in impacts.batches(GRAINS.replace(**{"contact.mu": 0.1}))] == \
        ["batch-mu0.1"]
    frictionless = impacts.scenes(True, GRAINS.replace(**{"contact.mu": 0.0}))
    assert {u.test for u in frictionless["batch-mu0"].impacts} == {"normal", "counter-rotating"}


def test_the_beds_are_the_scenes_at_its_step():
    for bed in (packing.bed_scene(True, GRAINS), contact_forces.packing_scene(True, GRAINS),
                sheared.case_scene(True, GRAINS)):
        assert bed.particles.diameter == 0.002 and bed.bed.layers == 3
        assert bed.time.dt == GRAINS.time.dt
    assert packing.bed_scene(True, GRAINS).fluid.shields == 0.0
    assert sheared.case_scene(True, GRAINS).fluid.shields == 0.8
    assert sheared.flow(sheared.case_scene(True, GRAINS)) == "tau* = 0.8"


def test_the_paper_packs_the_disordered_bed_in_the_full_configuration_only():
    """The lattice's scenes are the ones the suite has always run (their hashes name the
    results); the full configuration adds the deposition on random fixed heights under
    the engines' law, with its own ensemble; --quick keeps the lattice alone."""
    quick, full = packing.scenes(True), packing.scenes(False)
    assert list(quick) == ["bed-engine-equivalent"]
    assert list(full) == ["bed-engine-equivalent", "bed-model", "deposition-engine-equivalent"]
    assert (quick["bed-engine-equivalent"].hash, full["bed-engine-equivalent"].hash,
            full["bed-model"].hash) == ("586ac63dd9f60f9c", "3032bfbe0ebcec49",
                                        "f51006b291984b14")
    rained = full["deposition-engine-equivalent"]
    assert (rained.bed.preparation, rained.bed.fixed_heights) == ("deposition", "random")
    assert rained == engine_equivalent(rained) and rained.bed.layers == 14
    # Scene.deposition_packing (0.974 s) rounded up
    assert rained.time.packing == 1.0 >= rained.deposition_packing
    assert set(packing.ensembles(True)) == {"bed"}
    members = packing.ensembles(False)["deposition"]
    assert len(members) == packing.ENSEMBLE and next(iter(members.values())) == rained
    assert {s.bed.preparation for s in members.values()} == {"deposition"}


def test_a_scenes_bed_packs_as_the_scene_prepares_it():
    """A user's deposition is packed as a deposition, long enough for its layers; a user's
    scene adds no other preparation."""
    rained = GRAINS.replace(**{"bed.preparation": "deposition", "bed.jitter": None,
                               "time.packing": 2.0})
    planned_scenes = packing.scenes(True, rained)
    assert list(planned_scenes) == ["bed-engine-equivalent"]
    bed = planned_scenes["bed-engine-equivalent"]
    assert bed.bed.preparation == "deposition" and bed.bed.layers == 3
    assert packing.QUICK["packing"] < bed.deposition_packing <= bed.time.packing
    assert list(packing.scenes(False, GRAINS)) == ["bed-engine-equivalent", "bed-model"]


def test_a_step_past_a_laws_limit_is_lowered():
    """Table 1's ks / kn with these grains: the engine-equivalent law (sphere inertia)
    limits the bed's step to 1.0e-6 s, below the scene's 1.2e-6 s, which the model's
    passes (1.55e-6 s)."""
    stiff_shear = GRAINS.replace(**{"contact.ks": 5e5, "bed.layers": 14, "time.dt": 1.2e-6})
    raw = setup.still_bed(stiff_shear, 4, packing.DT)
    assert verdict(raw)[0] and not verdict(engine_equivalent(raw))[0]
    bed = packing.bed_scene(True, stiff_shear)
    limit = float(verdict(engine_equivalent(raw))[1]["dt_crit"])
    assert bed.time.dt == pytest.approx(setup.STEP_FRACTION * limit)
    ctx = Context(out=Path("."), codes=("native",), quick=True, tolerances=load(),
                  base=stiff_shear, suite="packing")
    setup.step_gap(ctx, bed)
    assert "past the check's critical step" in ctx.gaps[0]["why"]


def test_the_map_is_around_the_scenes_kn_and_dt():
    planned_scenes = stiffness.scenes(True, GRAINS)
    grid = [s for s, _, col, _ in planned_scenes.values() if col is not None]
    assert {s.contact.kn for s in grid} == {2e6}
    assert planned_scenes["scene-dt"][0].time.dt == GRAINS.time.dt
    assert planned_scenes["kn-100x-dt"][0].contact.kn == 2e8
    assert planned_scenes["scene-flow"][0].fluid.shields == 0.8
    assert "paper-dt-2e-5" not in planned_scenes
    # explicit bodies: its own bodies are its cells beside the map
    own = stiffness.extreme_scenes(True, BODIES)
    assert own["scene-dt"][0] == BODIES and set(own) == {"scene-dt", "kn-100x-dt"}


def test_the_forcing_grain_is_the_scenes():
    planned_scenes = forcing.scenes(True, GRAINS)
    grain = planned_scenes["carried"]
    assert grain.particles.diameter == 0.002 and grain.body[0].y == 2 * 0.002
    assert grain.width == 4 * 0.002 and grain.shear_velocity == forcing.U_STAR
    settling = planned_scenes["settling"]
    assert forcing.relaxation_rate(settling) * settling.time.dt == \
        pytest.approx(forcing.relaxation_rate(forcing.scenes(True)["settling"]) * forcing.DT)
    assert set(forcing.scenes(True, GRAINS.replace(**{"run.gravity": 0.0,
                                                       "fluid.shields": 0.0}))) == \
        {"carried", "turbulent"}


@pytest.mark.parametrize("scene, skipped", [
    (GRAINS, set()),
    (DRY, {"sheared", "forcing"}),
    (GRAINS.replace(**{"fluid.shields": 0.0}), {"sheared"}),
    (BODIES, {"packing", "contact_forces", "sheared", "forcing"}),
])
def test_the_suites_a_scene_makes_meaningless(scene, skipped):
    reasons = {name: runner.skip_reason(m, scene) for name, m in runner.suites().items()}
    assert {name for name, why in reasons.items() if why} == skipped
    for name, module in runner.suites().items():
        assert runner.skip_reason(module, None) == ""  # the paper's: nothing skipped
        if name not in skipped:
            assert runner.suite_cases(module, True, scene)
        else:
            assert runner.suite_cases(module, True, scene) == []


def test_a_skipped_suite_is_not_passed():
    registry = runner.suites()
    ctx = Context(out=Path("."), codes=("native",), quick=True, tolerances=load(),
                  base=DRY, setup=setup.describe(DRY, "dry.toml"),
                  skipped={"sheared": "no fluid"})
    summary = output.summary(ctx, registry, {"stiffness": 1.0}, 1.0, version="x")
    assert summary["passed"] and summary["skipped"]["sheared"]["reason"] == "no fluid"
    assert summary["setup"] == dict(scene="dry.toml", hash=DRY.hash, what="the scene dry.toml")
    table = output.table(summary)
    assert "skipped [sheared] (not passed): no fluid" in table
    assert "PASSED (1 suite ran; 1 skipped, not passed: sheared)" in table
    nothing = output.summary(ctx, registry, {}, 1.0, version="x")
    assert not nothing["passed"] and "NOTHING RUN" in output.table(nothing)
    paper = output.summary(Context(out=Path("."), codes=("native",), quick=True,
                                   tolerances=load(), setup=setup.describe(None)),
                           registry, {"stiffness": 1.0}, 1.0, version="x")
    assert paper["setup"]["hash"] is None and paper["skipped"] == {}
