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
from bedload.crosscheck.tolerances import ROWS, Tolerance, ToleranceError, judge, load
from bedload.crosscheck.variants import ENGINE_EQUIVALENT, engine_equivalent
from bedload.engines import equivalence
from crosscheck_helpers import fake_result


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


def test_a_difference_beyond_tolerance_fails_unless_a_law_row_explains_it():
    tol = Tolerance("t", 1e-3, "relative", "why", rows=("inertia",))
    inside = judge(tol, 1.0005, 1.0, _table(inertia="approximated"))
    assert inside["status"] == "pass" and inside["explained_by"] == []
    explained = judge(tol, 1.01, 1.0, _table(inertia="approximated"))
    assert explained["status"] == "reported" and explained["explained_by"] == ["inertia"]
    assert judge(tol, 1.01, 1.0, _table())["status"] == "fail"
    assert judge(tol, 1.01, 1.0, None)["status"] == "fail"  # the native model
    # against the code's own law no row can explain a difference
    own = judge(tol, 1.01, 1.0, _table(inertia="approximated"), own_law=True)
    assert own["status"] == "fail"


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
SCENE = stiffness.map_scene(1e7, 0.5)


@pytest.mark.parametrize("status", ["blown-up", "failed"])
def test_a_stopped_run_blew_up(status):
    observed, reason, _ = stiffness.classify(status, "why", None, SCENE, True)
    assert observed == "blew-up" and "why" in reason


def test_a_bed_still_moving_after_settling_is_inaccurate():
    observed, reason, values = stiffness.classify(
        "finished", "", fake_result(0.1, 2 * REST_SPEED, 1e-9), SCENE, True)
    assert observed == "inaccurate" and "not at rest" in reason
    # a sheared cell is not asked to come to rest
    assert stiffness.classify("finished", "", fake_result(0.1, 2 * REST_SPEED, 1e-9),
                              SCENE, False)[0] == "stable"


def test_an_overlap_past_the_energy_bound_is_inaccurate():
    bound = stiffness.overlap_bound(SCENE, 0.1)
    # 2 v sqrt(m / kn) + N W / kn, worked out by hand
    m, kn = SCENE.mass, SCENE.contact.kn
    assert bound == pytest.approx(2 * 0.1 * math.sqrt(m / kn) + SCENE.n_loose * SCENE.weight / kn)
    assert stiffness.classify("finished", "", fake_result(0.1, 0.5 * REST_SPEED, 1.01 * bound),
                              SCENE, True)[0] == "inaccurate"
    assert stiffness.classify("finished", "", fake_result(0.1, 0.5 * REST_SPEED, 0.99 * bound),
                              SCENE, True)[0] == "stable"


@pytest.mark.parametrize("predicted, observed, expected", [
    (True, "stable", "agree"), (True, "inaccurate", "unsafe"), (True, "blew-up", "unsafe"),
    (False, "stable", "conservative"), (False, "inaccurate", "agree"),
    (False, "blew-up", "agree")])
def test_agreement_with_the_check(predicted, observed, expected):
    assert stiffness.agreement(predicted, observed) == expected


def test_map_cells_sit_at_their_fraction_of_the_checks_step():
    from bedload.stability import verdict
    for kn in (1e5, 1e9):
        scene = stiffness.map_scene(kn, 2.0)
        assert scene.time.dt / verdict(scene)[1]["dt_crit"] == pytest.approx(2.0, rel=1e-9)
        # one damping ratio at every kn
        zeta = scene.contact.eta_n / (2 * math.sqrt(0.5 * scene.mass * scene.contact.kn))
        assert zeta == pytest.approx(stiffness.MAP_ZETA)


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
    n, cols = scene.n_loose, scene.bed.columns
    assert packing.lattice_coordination(scene) == pytest.approx(4 - 2 * cols / n)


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
