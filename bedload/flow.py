"""The carrier flow: rough-wall log law, exposure over the frontal disk, Nezu turbulence.

All elevations here are flow coordinates: y = 0 at the flow origin (docs/model.md, "Fluid").
The flow is steady, so everything a grain needs from it depends on its centre
elevation alone and is tabulated once per run (`flow_table`); the kernel only
interpolates. The same formulas serve the engines' generated inputs.
"""

from __future__ import annotations

import math

import numpy as np

from .constants import FLOW_TABLE_STEP, KAPPA, KS_OVER_Z0, NEZU_GAMMA, NEZU_U, NEZU_V
from .scene import Scene

# columns of the flow table
U_E, SU_PHI, SV_PHI, GAMMA, ROOT_1MG2, RENEWAL = range(6)


def _portable(ufunc):
    """numpy's `ufunc` (log, exp, a sine) evaluated in long double, then rounded to
    double. numpy's float64 transcendentals are its own SIMD routines on some
    processors and the C library's on others, so the last bit of a flow table, and
    every chaotic run on it, would depend on the processor; the long double ones are
    the C library's everywhere."""
    return lambda x: ufunc(np.asarray(x, dtype=np.longdouble)).astype(float)


_log, _exp, _asin, _sin, _cos = (_portable(f) for f in (np.log, np.exp, np.arcsin, np.sin,
                                                        np.cos))


def log_law(y, u_star, ks):
    """Mean velocity U(y) = (u*/kappa) ln(30 y / k_s), zero below y = k_s/30 (sec. 4.5)."""
    y = np.asarray(y, dtype=float)
    z0 = ks / KS_OVER_Z0
    u = u_star / KAPPA * _log(np.maximum(y, z0) / z0)
    return np.where(y > z0, u, 0.0)


def intensities(y, u_star, depth, z0):
    """Nezu's s_u, s_v (eq. 17) and the correlation gamma (eq. 18 with the sign that gives a positive
    Reynolds stress, docs/model.md)
    at y clamped to [k_s/30, h]."""
    y = np.clip(np.asarray(y, dtype=float), z0, depth)
    decay = _exp(-y / depth)
    gamma = NEZU_GAMMA * (1.0 - y / depth) * _exp(2.0 * y / depth)
    return NEZU_U * u_star * decay, NEZU_V * u_star * decay, gamma


def exposed_fraction(yc, r, z0):
    """Fraction of a frontal disk of radius r centred at yc that lies above z0."""
    a = np.clip((np.asarray(yc, dtype=float) - z0) / r, -1.0, 1.0)
    return (0.5 * math.pi + _asin(a) + a * np.sqrt(1.0 - a * a)) / math.pi


def disk_average(profile, yc, r, n=2001):
    """Average of profile(z) over a disk of radius r centred at yc, weighted by the chord
    2 sqrt(r^2 - (z - yc)^2): U_e, the flow over the exposed frontal disk. Substituting z = yc + r sin(t)
    makes the weight smooth (cos^2 t); the kink of U at k_s/30 limits the midpoint rule
    to about 1e-6 relative error at n = 2001."""
    t = (np.arange(n) + 0.5) / n * math.pi - 0.5 * math.pi
    w = _cos(t) ** 2
    z = np.asarray(yc, dtype=float)[..., None] + r * _sin(t)
    return (profile(z) * w).sum(axis=-1) / w.sum()


def renewal_eddy(y, u_star, depth, ks):
    """Eddy lifetime kappa y / s_u(y) with y clamped to [k_s, h] (docs/model.md, "Fluid")."""
    y = np.clip(np.asarray(y, dtype=float), ks, depth)
    su, _, _ = intensities(y, u_star, depth, ks / KS_OVER_Z0)
    with np.errstate(divide="ignore"):
        return np.where(su > 0, KAPPA * y / np.where(su > 0, su, 1.0), np.inf)


class FlowTable:
    """The steady flow felt by a grain as a function of its centre elevation, on a grid
    y_lo + k dy (flow coordinates). Columns: U_E, SU_PHI, SV_PHI, GAMMA, ROOT_1MG2,
    RENEWAL. Below the grid a grain is buried (all zero); above it, the last row."""

    def __init__(self, scene: Scene, still: bool = False):
        d, fl = scene.particles.diameter, scene.fluid
        r = 0.5 * d
        self.u_star = 0.0 if still else scene.shear_velocity
        self.ks = fl.ks_over_d * d
        self.z0 = self.ks / KS_OVER_Z0
        self.depth = fl.depth
        self.dy = FLOW_TABLE_STEP * d
        self.y_lo = self.z0 - r - self.dy
        n = int(math.ceil((fl.depth + r - self.y_lo) / self.dy)) + 2
        y = self.y_lo + self.dy * np.arange(n)
        profile = lambda z: log_law(np.minimum(z, fl.depth), self.u_star, self.ks)  # noqa: E731
        if fl.exposure == "area":
            ue = np.zeros(n)  # still water (the packing stage): U = 0 everywhere
            if self.u_star > 0:
                # U is smooth on a disk clear of its kinks (k_s/30, h): there 64 points
                # agree with 2001 to round-off, at a fraction of the cost
                smooth = (y - r > self.z0) & (y + r < fl.depth)
                ue[smooth] = disk_average(profile, y[smooth], r, n=64)
                ue[~smooth] = disk_average(profile, y[~smooth], r)
            phi = exposed_fraction(y, r, self.z0)
        else:
            ue = profile(y)
            phi = (y > self.z0).astype(float)
        su, sv, gamma = intensities(y, self.u_star, fl.depth, self.z0)
        renewal = scene.turbulence.renewal_scale * (
            renewal_eddy(y, self.u_star, fl.depth, self.ks)
            if scene.turbulence.renewal_time == "eddy"
            else np.full(n, float(scene.turbulence.renewal_time)))
        self.y = y
        self.table = np.ascontiguousarray(np.stack(
            [ue, su * phi, sv * phi, gamma, np.sqrt(1.0 - gamma**2), renewal], axis=1))

    def at(self, y):
        """Linear interpolation of the table at flow elevations y (as the kernel does)."""
        s = np.clip((np.asarray(y, dtype=float) - self.y_lo) / self.dy, 0.0, len(self.y) - 1.0)
        k = np.minimum(s.astype(int), len(self.y) - 2)
        f = (s - k)[..., None]
        return self.table[k] * (1.0 - f) + self.table[k + 1] * f
