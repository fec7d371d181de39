"""The closed forms of the impact suite (bedload.crosscheck.impact_theory) against an
independent RK4 integration of the same impact, and against the forms the issue gives
for gross sliding onto a fixed grain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedload.crosscheck.impact_theory import (Pair, normal_force, peak_force, rebound,
                                              rebound_angle, sliding_threshold, t_release)
from bedload.stability import contact_duration, restitution
from support.crosscheck import integrate_impact

KN, M = 9.45e6, 1.7e-4  # N/m, kg
V = 0.2  # m/s


@pytest.mark.parametrize("rule", ["paper", "clip"])
@pytest.mark.parametrize("eta", [0.4, 8.0, 30.0])
def test_normal_force_history_matches_an_integration(rule, eta):
    ref = integrate_impact(KN, eta, M, V, rule=rule)
    omega = math.sqrt(KN / M)
    zeta = eta / (2 * math.sqrt(M * KN))
    t_c = contact_duration(omega, zeta, rule)
    ours = normal_force(ref["t"], KN, eta, M, V, rule, t_c)
    peak = np.abs(ref["force"]).max()
    assert np.abs(ours - ref["force"]).max() < 1e-6 * peak
    assert peak_force(KN, eta, M, V) == pytest.approx(ref["force"].max(), rel=1e-8)
    # the impulse of the curve is (1 + e) m* v with the restitution of bedload.stability
    assert ref["e"] == pytest.approx(restitution(zeta, rule), abs=1e-7)


def test_peak_force_of_an_undamped_impact_is_v_sqrt_kn_m():
    assert peak_force(KN, 0.0, M, V) == pytest.approx(V * math.sqrt(KN * M), rel=1e-12)


def test_clip_release_is_the_zero_of_the_force():
    ref = integrate_impact(KN, 8.0, M, V, rule="clip")
    assert t_release(KN, 8.0, M) == pytest.approx(ref["t_end"], rel=1e-8)


@pytest.mark.parametrize("k2", [0.4, 0.75])
@pytest.mark.parametrize("angle", [50.0, 70.0, 85.0])
def test_gross_sliding_onto_a_fixed_grain(k2, angle):
    """rebound() gives the issue's e_t = 1 - mu (1 + e) v_n / v_t and
    omega' R = mu (1 + e) v_n / K^2, and the integration agrees."""
    mu, e = 0.1, 0.9
    r = 0.0025
    pair = Pair(M, k2 * M * r * r, math.inf, math.inf, r)
    vn, vt = V * math.cos(math.radians(angle)), V * math.sin(math.radians(angle))
    out = rebound(pair, vn, vt, 0.0, 0.0, mu, e)
    assert out["vt"] / vt == pytest.approx(1 - mu * (1 + e) * vn / vt, rel=1e-12)
    assert abs(out["w_g"]) * r == pytest.approx(mu * (1 + e) * vn / k2, rel=1e-12)
    # the spin is the one of a grain rolling forward: the contact point's slip falls
    assert abs(out["slip"]) < abs(vt)
    eta = 2 * 0.05 * math.sqrt(M * KN)
    ref = integrate_impact(KN, eta, M, vn, mu=mu, vt=vt, k2=k2)
    out = rebound(pair, vn, vt, 0.0, 0.0, mu, ref["e"])
    assert out["vt"] == pytest.approx(ref["vt"], rel=1e-9)
    assert out["w_g"] * r == pytest.approx(ref["spin_r"], rel=1e-9)


def test_counter_rotating_pair_changes_nothing_tangential():
    r = 0.0025
    pair = Pair(M, 0.4 * M * r * r, M, 0.4 * M * r * r, r)
    w = 100.0
    out = rebound(pair, V, 0.0, w, -w, 0.5, 0.9)
    assert out["vt"] == 0.0 and out["w_g"] == w and out["w_b"] == -w and out["slip"] == 0.0
    # the same spins in the same sense slide: the pair's slip is -2 R w
    same = rebound(pair, V, 0.0, w, w, 0.5, 0.9)
    assert same["jt"] != 0.0 and abs(same["slip"]) < 2 * r * w


def test_sliding_threshold_onto_a_fixed_grain():
    r = 0.0025
    for k2 in (0.4, 0.75):
        pair = Pair(M, k2 * M * r * r, math.inf, math.inf, r)
        mu, e = 0.5, 0.98
        # the rigid-body threshold dominates for Table 1's ks/kn = 1/4 and mu = 0.5
        expected = mu * max((1 + e) * (1 + 1 / k2), 4.0)
        assert sliding_threshold(pair, mu, e, 9.45e6, 9.45e6 / 4) == pytest.approx(expected)
        # at the threshold the slip of the rebound just reaches zero
        out = rebound(pair, 1.0, mu * (1 + e) * (1 + 1 / k2), 0.0, 0.0, mu, e)
        assert out["slip"] == pytest.approx(0.0, abs=1e-12)


def test_sliding_threshold_refuses_a_spring_stiffer_than_the_closed_form_allows():
    r = 0.0025
    pair = Pair(M, 0.4 * M * r * r, math.inf, math.inf, r)
    with pytest.raises(ValueError):
        sliding_threshold(pair, 0.5, 0.9, 1e7, 1e7)


def test_rebound_angle_is_measured_from_the_normal():
    assert rebound_angle(1.0, 1.0) == pytest.approx(45.0)
    assert rebound_angle(-1.0, 1.0) == pytest.approx(-45.0)
