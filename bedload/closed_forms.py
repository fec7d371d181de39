"""Closed-form answers of the verification cases (docs/testing.md), beside the restitution
and contact duration of a linear spring-dashpot impact in bedload.stability.

* Gross-sliding oblique impact onto a fixed grain (Chung, Y. C. & Ooi, J. Y. (2011),
  Granular Matter 13, 643-656, test 6, adapted to Coulomb friction on the spring-dashpot):
  the contact slides throughout, so the tangential impulse is mu times the normal one.
* Drag of eqs. 1 and 4 on a single grain, F = (a |u_r| + b) u_r: the terminal settling
  velocity in still water, the transient from rest, and the relaxation of a grain's slip
  in a steady flow without gravity (both Riccati equations solved exactly).
"""

from __future__ import annotations

import math

import numpy as np

from .constants import A2
from .scene import Scene


def gross_sliding(e_n: float, mu: float, v_n: float, v_t: float, k2: float):
    """(e_t, omega' R) of a grain without spin striking a fixed grain at normal speed
    v_n and tangential speed v_t, sliding throughout the contact:
    e_t = v_t'/v_t = 1 - mu (1 + e_n) v_n / v_t and omega' R = mu (1 + e_n) v_n / K^2,
    K^2 = I / (m R^2). Holds while v_t / v_n > mu (1 + e_n) (1 + 1/K^2), the end of the
    sticking range."""
    impulse = mu * (1.0 + e_n) * v_n  # tangential impulse / m
    return 1.0 - impulse / v_t, impulse / k2


def sliding_threshold(e_n: float, mu: float, k2: float) -> float:
    """Smallest v_t / v_n of a gross-sliding impact: the contact point must still slide
    when the impulse ends, v_t - J (1 + 1/K^2) > 0 with J = mu (1 + e_n) v_n."""
    return mu * (1.0 + e_n) * (1.0 + 1.0 / k2)


def drag_coefficients(scene: Scene):
    """(a, b) of the drag F = (a |u_r| + b) u_r (eqs. 1, 4): a = 1/2 rho A2 d^2 C_Dinf,
    b = 1/2 rho A2 d^2 24 nu / d."""
    d, fl = scene.particles.diameter, scene.fluid
    area = 0.5 * fl.density * A2 * d * d
    return area * fl.cd_inf, area * 24.0 * fl.viscosity / d


def terminal_velocity(a: float, b: float, weight: float) -> float:
    """The settling speed w at which the drag carries the submerged weight:
    a w^2 + b w = W."""
    return (-b + math.sqrt(b * b + 4.0 * a * weight)) / (2.0 * a)


def settling_velocity(t, mass: float, a: float, b: float, weight: float, v0=0.0):
    """Downward speed at time t of a grain in still water that falls at v0 at t = 0:
    m dv/dt = W - a v^2 - b v. With the roots w+ > 0 > w- of a w^2 + b w - W,
    (v - w+) / (v - w-) = ((v0 - w+) / (v0 - w-)) exp(-a (w+ - w-) t / m)."""
    disc = math.sqrt(b * b + 4.0 * a * weight)
    w_plus, w_minus = (-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)
    c = (np.asarray(v0, dtype=float) - w_plus) / (np.asarray(v0, dtype=float) - w_minus)
    r = c * np.exp(-a * (w_plus - w_minus) * np.asarray(t, dtype=float) / mass)
    return (w_plus - w_minus * r) / (1.0 - r)


def relaxed_slip(t, mass: float, a: float, b: float, u0: float):
    """Slip u_r = U - u at time t of a grain in a steady flow U with no other force,
    from u_r(0) = u0 > 0: m du_r/dt = -(a u_r + b) u_r, so
    u_r = b u0 / ((a u0 + b) exp(b t / m) - a u0)."""
    x = b * np.asarray(t, dtype=float) / mass
    return b * u0 / (a * u0 * np.expm1(x) + b * np.exp(x))
