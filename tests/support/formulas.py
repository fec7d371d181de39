"""The tests' own analytic formulas: a convergence order, the mean flow and its average
over a disk, computed independently of the package."""

from __future__ import annotations

import numpy as np


def order_of(dts, errors) -> float:
    """Least-squares slope of log(error) against log(dt)."""
    return float(np.polyfit(np.log(np.asarray(dts)), np.log(np.asarray(errors)), 1)[0])


def log_law(z, u_star, ks, depth):
    """The tests' own mean flow: (u*/kappa) ln(30 z / k_s) above k_s/30 (zero below),
    the surface value above the depth."""
    z = np.minimum(np.asarray(z, dtype=float), depth)
    z0 = ks / 30.0
    return np.where(z > z0, u_star / 0.4 * np.log(np.maximum(z, z0) / z0), 0.0)


def disk_mean(profile, yc, r, nr=400, nt=2000):
    """Mean of profile(z) over a disk of radius r centred at elevation yc: a 2-D
    quadrature over the disk (Gauss-Legendre in the radius with weight r dr, midpoint
    rule in the angle), independent of bedload.flow.disk_average."""
    x, w = np.polynomial.legendre.leggauss(nr)
    rad = 0.5 * (x + 1.0)
    wr = 0.5 * w * rad
    theta = (np.arange(nt) + 0.5) / nt * 2.0 * np.pi
    z = yc + r * rad[:, None] * np.sin(theta)[None, :]
    return float((profile(z) * wr[:, None]).sum() / nt / 0.5)
