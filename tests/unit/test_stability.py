"""The stability table: only the modes a scene can have, and bounds that are safe."""

import math
import sys

import numpy as np
import pytest

import bedload.stability  # noqa: F401 (the module; the package exports its function)
from support.scenes import D, explicit_scene, shipped

st = sys.modules["bedload.stability"]


def test_a_lone_body_has_no_contact_mode():
    """One grain settling at dt = 1e-5 s: no pair, no fixed grain, nothing touching;
    the table says which modes it left out and why, and the step is not refused."""
    scene = shipped("settling")
    table = st.stability(scene)
    left_out = table[table["dt_crit"].isna()]
    assert set(left_out["kind"]) == {"pair", "fixed", "bodies"}
    assert left_out["note"].str.startswith("left out: ").all()
    ok, worst = st.verdict(scene)
    assert ok and worst["kind"] == "drag"
    st.require_stable(scene)  # no UnstableError


def test_frictionless_scene_has_no_tangential_mode():
    scene = shipped("paper_tau0.50").replace(**{"contact.mu": 0.0})
    table = st.stability(scene)
    tangential = table[table["mode"] == "tangential"]
    assert tangential["dt_crit"].isna().all() and (tangential["note"] != "").all()


def test_gershgorin_bound_is_above_the_exact_mode(monkeypatch):
    """Beyond DENSE_MAX loose grains the network mode is a Gershgorin bound: never below
    the exact largest eigenvalue (a shorter, safe limit)."""
    bed = st._lattice(6, 6, D)
    bodies = [dict(x=float(x), y=float(y), fixed=bool(f)) for x, y, f in zip(*bed[:3])]
    scene = explicit_scene(bodies, **{"domain.width": bed[3]})
    exact, _, is_exact = st.highest_mode(*bed[:3], bed[3], scene)
    # the lattice of the bed scenes is the same network: the same highest mode
    bed_scene = shipped("paper_tau0.50").replace(**{
        "bed.columns": 6, "bed.layers": 6, "fluid.enabled": False, "turbulence.enabled": False})
    assert exact == pytest.approx(st.bed_mode(bed_scene)[0], rel=1e-12)
    monkeypatch.setattr(st, "DENSE_MAX", 10)
    bound, _, is_bound = st.highest_mode(*bed[:3], bed[3], scene)
    assert is_exact and not is_bound
    assert exact <= bound < 2.0 * exact


def test_tangential_mode_of_a_pair():
    """omega_t^2 = ks (1 + m r^2 / I) / m*: with sphere inertia and no added mass
    m r^2 / I = 2.5, so a pair's tangential mode is sqrt(3.5 ks / kn) times its normal one."""
    scene = explicit_scene([dict(x=0.01, y=0.01), dict(x=0.01 + D, y=0.01)],
                           **{"particles.inertia": "sphere", "contact.ks": 9.45e6})
    rows = st.stability(scene).set_index(["kind", "mode"])
    ratio = rows.loc[("pair", "tangential"), "omega"] / rows.loc[("pair", "normal"), "omega"]
    assert ratio == pytest.approx(math.sqrt(3.5), rel=1e-12)
    # the two grains as placed touch: their network mode is the same tangential mode
    assert rows.loc[("bodies", "network"), "omega"] == pytest.approx(
        rows.loc[("pair", "tangential"), "omega"], rel=1e-9)
    assert np.isnan(rows.loc[("fixed", "normal"), "dt_crit"])  # no fixed grain
