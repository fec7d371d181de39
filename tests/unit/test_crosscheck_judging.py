"""How the cross-check judges: the tolerance file, the verdict of one comparison, the
classification of a stiffness cell, and the geometry its packing suites measure."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bedload import Scene
from bedload.constants import REST_SPEED
from bedload.crosscheck import contact_forces, packing, stiffness
from bedload.crosscheck.tolerances import (ROWS, RowBound, Tolerance, ToleranceError,
                                          judge, load)
from bedload.crosscheck.variants import ENGINE_EQUIVALENT, engine_equivalent
from bedload.engines import equivalence
from support.crosscheck import fake_result


def test_every_shipped_tolerance_has_a_reason_and_real_rows():
    tolerances = load()
    assert len(tolerances.entries) >= 10
    table = equivalence("yade")
    assert set(ROWS) == set(table) == set(equivalence("liggghts"))
    for name, tol in tolerances.entries.items():
        assert len(tol.reason) > 80, name
        assert all(r in table for r in tol.rows + ((tol.row,) if tol.row else ())), name


def test_a_malformed_tolerance_is_refused(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text('[s.q]\nvalue = 1.0\nerror = "relative"\nreason = "r"\nrows = ["nope"]\n')
    with pytest.raises(ToleranceError, match="not a row"):
        load(path)
    path.write_text('[s.q]\nvalue = 1.0\nerror = "sideways"\nreason = "r"\n')
    with pytest.raises(ToleranceError, match="error must be"):
        load(path)


def _table(**treatments):
    return {row: dict(treatment=treatments.get(row, "exact"), how=f"{row} text")
            for row in ROWS}


def test_a_row_adds_its_bound_and_nothing_more():
    """Pass or fail only: a row that is not exact adds its bound to the tolerance. The
    mutant is the old rule, under which any exceedance with a non-exact row was
    'reported': here 1.01 against 1.0 with a bound of 0.5 % fails."""
    tol = Tolerance("t", 1e-3, "relative", "why", rows=("inertia",),
                    bounds={"inertia": RowBound(5e-3, "same", "measured")})
    inside = judge(tol, 1.0005, 1.0, _table(inertia="approximated"))
    assert inside["status"] == "pass" and inside["tolerance"] == pytest.approx(6e-3)
    within_bound = judge(tol, 1.005, 1.0, _table(inertia="approximated"))
    assert within_bound["status"] == "pass" and within_bound["explained_by"] == ["inertia"]
    assert within_bound["rows_detail"][0]["bound"] == pytest.approx(5e-3)
    beyond = judge(tol, 1.01, 1.0, _table(inertia="approximated"))
    assert beyond["status"] == "fail" and beyond["explained_by"] == ["inertia"]
    # an exact row adds nothing: 1.005 fails where the engine follows the scene
    assert judge(tol, 1.005, 1.0, _table())["status"] == "fail"
    assert judge(tol, 1.005, 1.0, None)["status"] == "fail"  # the native model
    # against the code's own law no row adds a bound
    assert judge(tol, 1.005, 1.0, _table(inertia="approximated"), own_law=True)["status"] \
        == "fail"
    assert {judge(tol, v, 1.0, _table(inertia="approximated"))["status"]
            for v in np.linspace(0.9, 1.1, 41)} == {"pass", "fail"}


def test_bounds_relative_and_from_the_case():
    rel = Tolerance("q", 3.0, "normalised", "why", rows=("slip_rule",),
                    bounds={"slip_rule": RowBound(0.02, "relative", "2 zeta")})
    # 2 % of q* = 10 is 0.2 = 0.4 combined errors of 0.5: allowed 3.4 errors, 1.7
    assert judge(rel, 11.7, 10.0, _table(slip_rule="approximated"), norm=0.5)["status"] \
        == "pass"
    assert judge(rel, 11.8, 10.0, _table(slip_rule="approximated"), norm=0.5)["status"] \
        == "fail"
    case = Tolerance("c", 0.0, "absolute", "why", rows=("no_tension",),
                     bounds={"no_tension": RowBound(None, "same", "closed forms")})
    table = _table(no_tension="approximated")
    assert judge(case, 0.03, 0.0, table, case_bounds={"no_tension": 0.03})["status"] == "pass"
    assert judge(case, 0.031, 0.0, table, case_bounds={"no_tension": 0.03})["status"] == "fail"
    with pytest.raises(ToleranceError, match="comes from the case"):
        judge(case, 0.03, 0.0, table)


def test_a_row_without_a_bound_is_refused(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text('[s.q]\nvalue = 1.0\nerror = "relative"\nreason = "r"\nrows = ["inertia"]\n')
    with pytest.raises(ToleranceError, match="needs a bound"):
        load(path)
    path.write_text(path.read_text() + '[s.q.bounds.inertia]\nvalue = 0.1\nreason = "m"\n')
    assert load(path)["s.q"].bounds["inertia"].value == 0.1


def test_errors_scales_and_the_time_step_check():
    bound = Tolerance("b", 0.0, "bound", "why")
    assert judge(bound, 0.5, 1.0, None)["status"] == "pass"
    assert judge(bound, 1.5, 1.0, None)["status"] == "fail"
    norm = Tolerance("n", 1.0, "normalised", "why", scaled_by="step")
    verdict = judge(norm, 1.1, 1.0, None, norm=0.5, scale=0.3)
    assert verdict["error"] == pytest.approx(0.2) and verdict["tolerance"] == pytest.approx(0.3)
    assert verdict["status"] == "pass"
    # a tolerance below the time-step error measured by a dt halving is a failure
    late = judge(norm, 1.1, 1.0, None, norm=0.5, scale=0.3, dt_error=0.4)
    assert late["status"] == "fail" and "dt halving" in late["judge_note"]
    assert judge(norm, 1.1, 1.0, _table(), norm=0.5, scale=0.3, dt_error=0.4,
                 own_law=True)["status"] == "fail"
    # against the scene's law the step is judged by the own-law record of the case
    assert judge(norm, 1.1, 1.0, _table(), norm=0.5, scale=0.3, dt_error=0.4)["status"] \
        == "pass"
    with pytest.raises(ToleranceError):
        judge(norm, 1.1, 1.0, None, norm=0.5)  # scaled, but no scale given


def test_engine_equivalent_keys():
    scene = engine_equivalent(Scene())
    assert scene.contact.normal_rule == "clip" and scene.particles.inertia == "sphere"
    assert math.isinf(scene.contact.en_max) and math.isinf(scene.contact.es_max)
    assert set(ENGINE_EQUIVALENT) == {"contact.normal_rule", "particles.inertia",
                                      "contact.en_max", "contact.es_max"}
    table = equivalence("yade", scene)
    assert table["no_tension"]["treatment"] == "exact"
    assert table["spring_caps"]["treatment"] == "exact"


# -- suite 5: classification ----------------------------------------------------------
BED = stiffness.Column("bed", 0.1, "sphere")
SCENE = stiffness.map_scene(BED, 0.5)


def _outcome(status, error="", result=None):
    from pathlib import Path

    from bedload.crosscheck.context import Outcome
    return Outcome("cell", "native", SCENE, status, result, error, 1.0, Path("/nonexistent"))


def _finished(vmax_packing, vmax_quiet, overlap_max):
    """A finished run's record: fake_result's energy and contacts, and frames as the
    scene's schedule has them (every grain, at rest, above the fixed row)."""
    from bedload.crosscheck.evidence import expected_frames
    result = fake_result(vmax_packing, vmax_quiet, overlap_max)
    n, due = SCENE.n_particles, expected_frames(SCENE)
    fixed = np.arange(n) < SCENE.bed.columns
    result.frames = pd.DataFrame(dict(
        t=np.repeat(np.arange(due) * 1e-3, n), id=np.tile(np.arange(n), due), x=0.0,
        y=np.tile(np.where(fixed, 0.0, 0.005), due), vx=0.0, vy=0.0, omega=0.0,
        fixed=np.tile(fixed, due)))
    return _outcome("finished", result=result)


def test_a_crash_is_a_failed_run_and_a_time_out_undecided_never_blow_ups():
    """The old classification called both "blew-up", which agreed with a predicted
    instability whatever the engine did."""
    observed, reason, _ = stiffness.observe(
        _outcome("failed", "LIGGGHTS failed with exit code 1 (log x)"), True)
    assert observed == "failed" and "exit code 1" in reason
    assert stiffness.agreement(False, observed) == "failed"
    observed, _, _ = stiffness.observe(_outcome("failed", "YADE timed out after 22 s"), True)
    assert observed == "timed-out" and stiffness.agreement(False, observed) == "undecided"


def test_the_native_diagnosis_is_a_blow_up():
    observed, reason, _ = stiffness.observe(
        _outcome("blown-up", "blow-up at t = 0.1 s: particle 3 shows a speed"), True)
    assert observed == "blew-up" and "particle 3" in reason


def test_a_bed_still_moving_after_settling_is_inaccurate():
    observed, reason, values = stiffness.observe(_finished(0.1, 2 * REST_SPEED, 1e-9), True)
    assert observed == "inaccurate" and "not at rest" in reason
    # a sheared cell is not asked to come to rest
    assert stiffness.observe(_finished(0.1, 2 * REST_SPEED, 1e-9), False)[0] == "stable"


def test_an_overlap_past_the_energy_bound_is_inaccurate():
    bound = stiffness.overlap_bound(SCENE, 0.1)
    # 2 v sqrt(m / kn) + N W / kn, worked out by hand
    m, kn = SCENE.mass, SCENE.contact.kn
    assert bound == pytest.approx(2 * 0.1 * math.sqrt(m / kn) + SCENE.n_loose * SCENE.weight / kn)
    assert stiffness.observe(_finished(0.1, 0.5 * REST_SPEED, 1.01 * bound), True)[0] == \
        "inaccurate"
    assert stiffness.observe(_finished(0.1, 0.5 * REST_SPEED, 0.99 * bound), True)[0] == \
        "stable"


@pytest.mark.parametrize("predicted, observed, expected", [
    (True, "stable", "agree"), (True, "inaccurate", "unsafe"), (True, "blew-up", "unsafe"),
    (False, "stable", "conservative"), (False, "inaccurate", "agree"),
    (False, "blew-up", "agree"), (False, "timed-out", "undecided"),
    (True, "timed-out", "undecided"), (False, "failed", "failed")])
def test_agreement_with_the_check(predicted, observed, expected):
    assert stiffness.agreement(predicted, observed) == expected


def test_map_cells_sit_at_their_fraction_of_the_checks_step():
    from bedload.stability import verdict
    for col in stiffness.COLUMNS_FULL:
        scene = stiffness.map_scene(col, 2.0)
        assert scene.time.dt / verdict(scene)[1]["dt_crit"] == pytest.approx(2.0, rel=1e-9)
        assert scene.contact.kn == stiffness.KN  # one kn: the columns differ in kind
    for col in (BED, stiffness.Column("bed", 0.5, "sphere")):
        scene = stiffness.map_scene(col, 2.0)
        zeta = scene.contact.eta_n / (2 * math.sqrt(0.5 * scene.mass * scene.contact.kn))
        assert zeta == pytest.approx(col.zeta)
    names = [c.name for c in stiffness.COLUMNS_FULL]
    assert len(set(names)) == len(names)


# -- suites 2 and 3: geometry and statics -------------------------------------------
def test_band_area_of_a_disk():
    r = 0.5
    assert packing.band_area([0.0], r, -1.0, 1.0)[0] == pytest.approx(math.pi * r * r)
    assert packing.band_area([0.0], r, 0.0, 1.0)[0] == pytest.approx(0.5 * math.pi * r * r)
    assert packing.band_area([5.0], r, 0.0, 1.0)[0] == 0.0


def test_the_hexagonal_bed_measures_as_the_lattice():
    scene = Scene().replace(**{"bed.layers": 4})
    # the ideal 2-D packing fraction pi / (2 sqrt 3) less the top row's missing grain
    phi = packing.hexagonal_fraction(scene)
    assert 0.85 < phi < math.pi / (2 * math.sqrt(3))


def test_plane_forces_carry_the_weight_above():
    """A grain (id 1) on a fixed grain (id 0) with one on top of it (id 2): the force
    through the plane above row k is the weight of the rows above."""
    w = 2.0
    frame = pd.DataFrame(dict(id=[0, 1, 2], y=[0.0, 0.9, 1.8]))
    row = contact_forces.rows_of(frame, 1.0)
    assert list(row.sort_index()) == [0, 1, 2]
    # (fx, fy) is the force of j on i
    contacts = pd.DataFrame(dict(t=[0.0, 0.0], i=[0, 2], j=[1, 1], fn=[2 * w, w],
                                 fy=[-2 * w, w], fx=[0.0, 0.0]))
    planes = contact_forces.plane_forces(contacts, row)
    assert planes["force"].tolist() == [2 * w, w]
    assert planes["grains_above"].tolist() == [2, 1]


def test_rest_bound_follows_the_fastest_grain():
    scene = Scene()
    frames = pd.DataFrame(dict(fixed=[True, False], vx=[0.0, 3e-6], vy=[0.0, 4e-6]))
    assert contact_forces.rest_bound(frames, scene, 0.01) == pytest.approx(
        2 * 5e-6 * scene.mass / (scene.weight * 0.01))
    assert np.isfinite(contact_forces.rest_bound(frames, scene, 0.01))


# -- suite 2's path against the native ensemble, and a run that did not finish ----------
def _packing_ctx(tmp_path):
    from bedload.crosscheck.context import Context
    ctx = Context(out=tmp_path, codes=("native", "yade"), quick=True, tolerances=load())
    ctx.suite = "packing"
    return ctx


def _judged(tmp_path, quantity, yade, members):
    """The record of YADE's value `yade` of `quantity` (a key of ENSEMBLE_QUANTITIES)
    judged in the suite's comparison against the native packings `members`."""
    scene = engine_equivalent(packing.bed_scene(True))
    base = dict(vmax_quiet=1e-9, vmean_quiet=1e-10, drift=1e-15, t_rest=0.14, t_decay=-0.2,
                solid_fraction=packing.hexagonal_fraction(scene), coordination=4.8,
                psi6_mean=1.0, solid_fraction_bulk=0.905, roughness_d=0.346,
                exposure_mean=0.6)
    ensemble = pd.DataFrame([dict(base, **{quantity: m}) for m in members])
    ctx = _packing_ctx(tmp_path)
    packing._compare(ctx, "bed", scene, {"native": base, "yade": dict(base, **{quantity: yade})},
                     ensemble)
    tolerance = next(q[1] for q in packing.ENSEMBLE_QUANTITIES if q[0] == quantity)
    rec, = [r for r in ctx.records if r["tolerance_name"] == tolerance]
    return rec


def test_a_path_is_judged_against_the_ensembles_spread(tmp_path):
    """Two ensemble sd from the mean passes; eight fails (the mutant: the old tolerance
    of one frame reported either, and failed neither). Six native packings: t_rest 0.14 s,
    sd 0.01 s."""
    members = [0.14 + 0.01 * k for k in (-1.5, -1, 0, 0, 1, 1.5)]
    assert _judged(tmp_path / "a", "t_rest", 0.16, members)["status"] == "pass"
    far = _judged(tmp_path / "b", "t_rest", 0.22, members)
    assert far["status"] == "fail" and far["reference_kind"] == "native ensemble of 6"


# synthetic disordered ensembles (members, the control: a bed the ensemble could have
# drawn, within about one spread; the mutant: a crystal's value, five spreads or more off)
DISORDERED = dict(psi6_mean=([0.70, 0.66, 0.74, 0.68, 0.72, 0.70], 0.73, 1.0),
                  solid_fraction_bulk=([0.865, 0.87, 0.86, 0.875, 0.862, 0.868], 0.868, 0.905),
                  roughness_d=([0.70, 0.72, 0.65, 0.75, 0.68, 0.74], 0.73, 0.346),
                  exposure_mean=([0.55, 0.60, 0.50, 0.58, 0.52, 0.57], 0.56, 0.9),
                  coordination=([4.55, 4.6, 4.5, 4.7, 4.52, 4.65], 4.6, 5.1))


@pytest.mark.parametrize("quantity", sorted(DISORDERED))
def test_a_wrong_engine_bed_fails_against_the_ensemble(tmp_path, quantity):
    members, inside, wrong = DISORDERED[quantity]
    assert _judged(tmp_path / "control", quantity, inside, members)["status"] == "pass"
    mutant = _judged(tmp_path / "mutant", quantity, wrong, members)
    assert mutant["status"] == "fail" and mutant["error"] > 4.0


def test_a_crystals_measures_are_judged_to_their_resolution(tmp_path):
    """Every seed of a lattice packs the same crystal: the ensemble's spread is zero and
    the quantity's resolution floors it. One grain out of order passes |psi_6| (1/N), a
    third of the bed does not; the bulk fraction passes within the bed's compression and
    fails a defect's ~1/N."""
    scene = engine_equivalent(packing.bed_scene(True))
    n = scene.n_loose
    assert _judged(tmp_path / "a", "psi6_mean", 1.0 - 1.0 / n, [1.0] * 6)["status"] == "pass"
    assert _judged(tmp_path / "b", "psi6_mean", 0.7, [1.0] * 6)["status"] == "fail"
    phi = 0.905
    floor = packing.compression(scene) * packing.hexagonal_fraction(scene)
    assert _judged(tmp_path / "c", "solid_fraction_bulk", phi + floor, [phi] * 6)["status"] \
        == "pass"
    assert _judged(tmp_path / "d", "solid_fraction_bulk", phi - 1.0 / n, [phi] * 6)["status"] \
        == "fail"


def test_a_measure_the_bed_lacks_is_a_gap(tmp_path):
    """A bed too thin for a bulk has no bulk fraction (None): a gap, no verdict."""
    scene = engine_equivalent(packing.bed_scene(True))
    ctx = _packing_ctx(tmp_path)
    members = pd.DataFrame(dict(solid_fraction_bulk=[None] * 6))
    quantity = next(q for q in packing.BED if q[0] == "solid_fraction_bulk")
    assert packing.judge_ensemble(ctx, "bed", scene, "yade", dict(solid_fraction_bulk=None),
                                  members, quantity) is None
    assert not ctx.records and "does not have it" in ctx.gaps[0]["why"]


def test_a_run_that_did_not_finish_fails_its_suite(tmp_path):
    """The mutant: the old context recorded a gap, and the suite passed."""
    from bedload.crosscheck.context import Outcome
    from bedload.crosscheck.output import summary
    ctx = _packing_ctx(tmp_path)
    ctx.failed_run(Outcome("bed", "yade", packing.bed_scene(True), "failed", None,
                           "yade failed with exit code 1", 1.0, tmp_path / "run"))
    rec, = ctx.records
    assert rec["status"] == "fail" and rec["outcome"] == "failed"
    done = summary(ctx, {"packing": packing}, {"packing": 1.0}, 1.0, version="0")
    assert not done["passed"] and done["counts"]["fail"] == 1
