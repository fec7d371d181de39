"""The threshold of motion (bedload.analysis.threshold): a reference-rate crossing found
where a synthetic q*(tau*) of known threshold puts it, its error from the q* errors, and
the Shields curve's fit at its published limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedload.analysis.threshold import Q_REF, crossing, d_star, shields_curve, threshold

TAU = np.array([0.02, 0.035, 0.05, 0.065, 0.08, 0.1, 0.13, 0.17, 0.22, 0.3])


def excess(tau, tau_c, a=8.0):
    """Meyer-Peter & Mueller's form: q* = a (tau* - tau_c)^1.5."""
    return a * np.maximum(tau - tau_c, 0.0) ** 1.5


@pytest.mark.parametrize("tau_c", [0.03, 0.06, 0.11])
def test_the_crossing_of_a_known_curve(tau_c):
    """Where q* = 8 (tau* - tau_c)^1.5 reaches Q_REF: tau_c + (Q_REF/8)^(2/3), exactly
    where both bracketing tau* move grains (q*^(2/3) is linear there; linear in q* it
    would be off by 4e-4 and 2e-3, the mutant below), within the bracket where the lower
    one is below tau_c (0.11: q* = 0 at 0.1)."""
    exact = tau_c + (Q_REF / 8.0) ** (2.0 / 3.0)
    q = excess(TAU, tau_c)
    found = threshold(TAU, q, np.full(TAU.size, 1e-4))
    assert found["below"] <= exact <= found["above"]
    assert 0 < found["err"] < 0.01
    k = int(np.searchsorted(TAU, exact))
    if q[k - 1] > 0:
        assert found["tau_c"] == pytest.approx(exact, abs=1e-12)
        linear = TAU[k - 1] + (TAU[k] - TAU[k - 1]) * (Q_REF - q[k - 1]) / (q[k] - q[k - 1])
        assert abs(linear - exact) > 3e-4


def test_the_error_grows_with_the_errors_of_q():
    q = excess(TAU, 0.06)
    small = threshold(TAU, q, np.full(TAU.size, 1e-4))["err"]
    large = threshold(TAU, q, np.full(TAU.size, 3e-3))["err"]
    assert large > 5 * small


def test_one_noisy_point_above_the_reference_does_not_lower_the_threshold():
    """The mutant: a single point above Q_REF at tau* = 0.035 that a first-crossing rule
    would take for the threshold."""
    q = excess(TAU, 0.06)
    noisy = q.copy()
    noisy[1] = 5 * Q_REF
    assert crossing(TAU, noisy) == crossing(TAU, q) > 0.06


def test_no_crossing_is_nan():
    assert math.isnan(threshold(TAU, np.zeros(TAU.size), np.zeros(TAU.size))["tau_c"])
    assert math.isnan(crossing(TAU, excess(TAU, 0.0) + 1.0))  # moving from the first tau*


def test_the_shields_curve_at_its_limits_and_the_papers_grains():
    """Soulsby & Whitehouse (1997): 0.30 for vanishing D*, 0.055 for large D*; the
    paper's 5 mm grains in water: D* = 126, tau*_c = 0.053."""
    assert shields_curve(0.0) == pytest.approx(0.30)
    assert shields_curve(1e9) == pytest.approx(0.055)
    dstar = d_star(0.005, 2.65, 9.81, 1e-6)
    assert dstar == pytest.approx(126.5, abs=0.1)
    assert shields_curve(dstar) == pytest.approx(0.0526, abs=1e-4)
