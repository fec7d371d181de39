"""The closed forms of the verification cases (bedload.closed_forms) solve the equations
they claim to: each checked against its own differential equation by finite differences,
and at its limits."""

from __future__ import annotations

import numpy as np
import pytest

from bedload.closed_forms import (drag_coefficients, gross_sliding, relaxed_slip,
                                  settling_velocity, sliding_threshold, terminal_velocity)
from support.scenes import paper_scene

M = 2.06e-4  # kg, a Table 1 grain with added mass


@pytest.mark.parametrize("v0", [0.0, 0.3, 1.4])
def test_settling_velocity_solves_its_equation(v0):
    a, b = drag_coefficients(paper_scene(**{"fluid.viscosity": 1e-4}))
    weight = 1.06e-3  # N
    t = np.linspace(0.0, 0.3, 3001)
    v = settling_velocity(t, M, a, b, weight, v0)
    assert v[0] == pytest.approx(v0, abs=1e-12)
    dvdt = np.gradient(v, t)
    force = weight - a * v**2 - b * v
    residual = M * dvdt - force
    assert np.abs(residual[1:-1]).max() < 1e-4 * max(weight, np.abs(force).max())
    w = terminal_velocity(a, b, weight)
    assert a * w * w + b * w == pytest.approx(weight, rel=1e-12)
    assert v[-1] == pytest.approx(w, rel=1e-3)
    assert np.allclose(settling_velocity(t, M, a, b, weight, w), w, rtol=1e-12)


def test_relaxed_slip_solves_its_equation():
    a, b = drag_coefficients(paper_scene(**{"fluid.viscosity": 1e-3}))
    t = np.linspace(0.0, 0.03, 3001)
    u = relaxed_slip(t, M, a, b, 1.5)
    assert u[0] == pytest.approx(1.5, rel=1e-12)
    residual = M * np.gradient(u, t) + (a * u + b) * u
    assert np.abs(residual[1:-1]).max() < 1e-4 * (a * 1.5 + b) * 1.5
    assert np.all(np.diff(u) < 0) and u[-1] > 0


def test_gross_sliding_impulse_and_threshold():
    e_n, mu, k2, vn = 0.98, 0.1, 0.75, 0.1
    vt = 2.0 * sliding_threshold(e_n, mu, k2) * vn
    e_t, spin = gross_sliding(e_n, mu, vn, vt, k2)
    jt = mu * (1 + e_n) * vn  # the tangential impulse per unit mass
    assert e_t == pytest.approx(1 - jt / vt) and spin == pytest.approx(jt / k2)
    # at the threshold the contact point stops sliding as the impulse ends
    vt = sliding_threshold(e_n, mu, k2) * vn
    e_t, spin = gross_sliding(e_n, mu, vn, vt, k2)
    assert e_t * vt - spin == pytest.approx(0.0, abs=1e-15)
