"""Exact results of a two-grain impact under the linear spring-dashpot with Coulomb
friction: the benchmarks of Chung, Y. C. & Ooi, J. Y. (2011), Benchmark tests for
verifying discrete element modelling codes at particle impact level, Granular Matter 13,
643-656, adapted to this contact law and to a grain (g) striking a target (b) that is a
second free grain or a fixed one (infinite mass and inertia).

Frame: n is the unit vector from the target to the grain, t = (-n_y, n_x). The grain
approaches at v_n (> 0) and moves past the target at v_t along t; spins are about z.
The slip of the grain's contact point on the target's is s = v_t - R (omega_g + omega_b).
The restitution e and the contact duration come from `bedload.stability` (the closed
forms of the "paper" and "clip" normal rules).

In gross sliding the friction impulse is mu J_n against the slip, J_n = m* (1 + e) v_n,
which gives, for a fixed target (K^2 = I / (m R^2)):
    e_t = v_t' / v_t = 1 - mu (1 + e) v_n / v_t,   omega' R = mu (1 + e) v_n / K^2.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Pair:
    """Masses and rotational inertias of grain and target (math.inf: fixed), radius R."""

    m_g: float
    i_g: float
    m_b: float
    i_b: float
    radius: float

    @property
    def m_star(self) -> float:
        return 1.0 / (1.0 / self.m_g + 1.0 / self.m_b)

    @property
    def slip_compliance(self) -> float:
        """d(slip)/d(tangential impulse): 1/m* + R^2 (1/I_g + 1/I_b)."""
        return 1.0 / self.m_star + self.radius**2 * (1.0 / self.i_g + 1.0 / self.i_b)

    @property
    def k2(self) -> float:
        """K^2 = I / (m R^2) of the grain."""
        return self.i_g / (self.m_g * self.radius**2)


def oscillator(kn: float, eta_n: float, m_star: float):
    """(omega_0, zeta, omega_d) of the normal spring-dashpot."""
    omega = math.sqrt(kn / m_star)
    zeta = eta_n / (2.0 * math.sqrt(m_star * kn))
    if zeta >= 1.0:
        raise ValueError(f"zeta = {zeta:.3g}: an overdamped contact does not rebound")
    return omega, zeta, omega * math.sqrt(1.0 - zeta * zeta)


def normal_force(t, kn: float, eta_n: float, m_star: float, vn: float, rule: str,
                 t_contact: float):
    """F_n(t) from the touch at t = 0: kn xi + eta_n xi' for the free linear oscillator
    xi = (v_n / omega_d) exp(-zeta omega_0 t) sin(omega_d t); zero outside the contact
    ("paper": it lasts t_contact and may turn tensile; "clip": max(0, .) and zero once
    it has vanished)."""
    omega, zeta, omega_d = oscillator(kn, eta_n, m_star)
    t = np.asarray(t, dtype=float)
    decay = np.exp(-zeta * omega * t)
    xi = vn / omega_d * decay * np.sin(omega_d * t)
    rate = vn * decay * (np.cos(omega_d * t) - zeta * omega / omega_d * np.sin(omega_d * t))
    force = kn * xi + eta_n * rate
    inside = (t >= 0.0) & (t <= t_contact)
    if rule == "clip":
        # the grain leaves at the first zero of the force: beyond it, no force
        first_zero = t_release(kn, eta_n, m_star)
        inside &= t <= first_zero
        force = np.maximum(force, 0.0)
    return np.where(inside, force, 0.0)


@functools.lru_cache(maxsize=64)
def t_release(kn: float, eta_n: float, m_star: float) -> float:
    """Time of the first zero of kn xi + eta_n xi' after the peak (the "clip" release),
    by bisection between the peak and the half period pi / omega_d (where xi = 0 and
    the dashpot pulls)."""
    omega, zeta, omega_d = oscillator(kn, eta_n, m_star)
    lo, hi = _t_peak(kn, eta_n, m_star), math.pi / omega_d

    def force(t):
        return float(normal_force(t, kn, eta_n, m_star, 1.0, "paper", math.inf))

    for _ in range(100):  # halves the interval past the resolution of a double
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if force(mid) > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def _t_peak(kn: float, eta_n: float, m_star: float) -> float:
    omega, zeta, omega_d = oscillator(kn, eta_n, m_star)
    a = zeta * omega
    amp_s, amp_c = (kn - eta_n * a) / omega_d, eta_n
    # F ~ exp(-a t) (A sin + B cos): dF/dt = 0 where (omega_d A - a B) cos = (a A + omega_d B) sin
    return math.atan2(omega_d * amp_s - a * amp_c, a * amp_s + omega_d * amp_c) / omega_d


def peak_force(kn: float, eta_n: float, m_star: float, vn: float) -> float:
    """Largest normal force of the impact (the same for both normal rules)."""
    t_peak = _t_peak(kn, eta_n, m_star)
    return float(normal_force(t_peak, kn, eta_n, m_star, vn, "paper", math.inf))


def rebound(pair: Pair, vn: float, vt: float, w_g: float, w_b: float, mu: float,
            e: float) -> dict:
    """Velocities after a gross-sliding impact (or one with no slip at all): relative
    normal and tangential velocity, spins, and the slip of the contact point."""
    s0 = vt - pair.radius * (w_g + w_b)
    jn = pair.m_star * (1.0 + e) * vn
    jt = -math.copysign(mu * jn, s0) if s0 != 0.0 else 0.0  # on the grain, along t
    return dict(vn=e * vn, vt=vt + jt / pair.m_star, w_g=w_g - pair.radius * jt / pair.i_g,
                w_b=w_b - pair.radius * jt / pair.i_b, slip=s0 + jt * pair.slip_compliance,
                jn=jn, jt=jt)


def sliding_threshold(pair: Pair, mu: float, e: float, kn: float, ks: float) -> float:
    """|s0| / v_n at and above which the contact slides from touch to release:
    the friction impulse mu J_n must not stop the slip (rigid-body condition), and the
    tangential spring must reach the Coulomb limit at once, ks |s0| >= mu kn v_n. The
    second stays sufficient through the contact while ks m* (slip compliance) <= kn
    (the slip then falls no faster than the limit grows)."""
    if ks * pair.m_star * pair.slip_compliance > kn:
        raise ValueError("ks m* (1/m* + R^2 (1/I_g + 1/I_b)) > kn: the sliding threshold "
                         "has no closed form")
    return mu * max((1.0 + e) * pair.m_star * pair.slip_compliance, kn / ks)


def rebound_angle(slip: float, vn: float) -> float:
    """Angle (degrees) of the contact point's rebound velocity from the normal."""
    return math.degrees(math.atan2(slip, vn))
