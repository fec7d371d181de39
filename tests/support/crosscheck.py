"""For the cross-check's tests: an independent integration of a two-grain impact
(to check the closed forms of bedload.crosscheck.impact_theory against), and stand-ins
for a run's result (to check the classification of suite 5)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pandas as pd


def integrate_impact(kn, eta_n, m_star, vn, rule="paper", mu=0.0, vt=0.0, k2=None,
                     steps=20_000):
    """RK4 of one impact with a fixed normal, the overlap xi'' = -F_n / m*, until the
    overlap closes ("paper") or the force first vanishes ("clip": F_n = max(0, kn xi +
    eta_n xi')), the end placed within its last step by linear interpolation. In gross
    sliding a friction force mu F_n acts against the slip of a grain of mass m* onto a
    fixed grain. Returns the force history, the end time, the restitution, and with mu
    the tangential velocity and R times the spin after the impact."""
    omega = math.sqrt(kn / m_star)
    h = 2.0 * math.pi / omega / steps

    def force(xi, rate):
        f = kn * xi + eta_n * rate
        return max(f, 0.0) if rule == "clip" else f

    def accel(xi, rate):
        return -force(xi, rate) / m_star

    xi, rate, t = 0.0, vn, 0.0
    times, forces = [0.0], [force(0.0, vn)]
    while True:
        a1, b1 = rate, accel(xi, rate)
        a2, b2 = rate + 0.5 * h * b1, accel(xi + 0.5 * h * a1, rate + 0.5 * h * b1)
        a3, b3 = rate + 0.5 * h * b2, accel(xi + 0.5 * h * a2, rate + 0.5 * h * b2)
        a4, b4 = rate + h * b3, accel(xi + h * a3, rate + h * b3)
        new_xi = xi + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        new_rate = rate + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)
        f_old, f_new = kn * xi + eta_n * rate, kn * new_xi + eta_n * new_rate
        end = new_xi <= 0.0 if rule == "paper" else (f_new <= 0.0 and new_rate < 0.0)
        if end:
            s = (xi / (xi - new_xi)) if rule == "paper" else (f_old / (f_old - f_new))
            rate_end = rate + s * (new_rate - rate)
            t += s * h
            break
        xi, rate, t = new_xi, new_rate, t + h
        times.append(t)
        forces.append(force(xi, rate))
    impulse = m_star * (vn - rate_end)
    out = dict(t=np.array(times), force=np.array(forces), e=-rate_end / vn, t_end=t,
               impulse=impulse)
    if mu and k2 is not None:
        jt = -math.copysign(mu * impulse, vt)
        out.update(vt=vt + jt / m_star, spin_r=-jt / (k2 * m_star))
    return out


def fake_result(vmax_packing, vmax_quiet, overlap_max):
    """An object with the energy and contacts a classified run holds."""
    energy = pd.DataFrame(dict(t=[-0.1, -0.05, 0.0, 0.01], ke=[0.0, 1.0, 0.0, 0.0],
                               vmax=[0.0, vmax_packing, vmax_quiet, vmax_quiet]))
    contacts = pd.DataFrame(dict(t=[0.0], i=[0], j=[1], fn=[1.0], fs=[0.0], fx=[0.0],
                                 fy=[0.0], overlap=[overlap_max]))
    return SimpleNamespace(energy=energy, contacts=contacts)
