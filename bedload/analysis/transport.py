"""Sediment transport rate (the paper's Fig. 8)."""

from __future__ import annotations

import math

import numpy as np

from ..results import Result
from ..constants import A3


def transport_rate(result: Result, t_from: float = 0.0) -> float:
    """Dimensionless transport rate q* = q / sqrt((s - 1) g d^3), q the grain volume
    carried per unit time and unit width: (A3 d^3 / (W d)) sum_i u_pi, averaged over the
    sheared frames with t >= t_from. W d is the cross-section of the 2-D domain
    (width W, one diameter between the walls)."""
    scene = result.scene
    d = scene.particles.diameter
    f = result.frames
    f = f[(f["t"] >= t_from) & ~f["fixed"]]
    if f.empty:
        return math.nan
    sum_u = f.groupby("t")["vx"].sum().mean()
    q = A3 * d**3 * sum_u / (scene.width * d)
    s = scene.specific_gravity
    return float(q / math.sqrt((s - 1.0) * scene.run.gravity * d**3))


def moved_distance(result: Result) -> np.ndarray:
    """Streamwise distance each loose grain travelled during the sheared run, in d."""
    f = result.frames
    f = f[(f["t"] >= 0.0) & ~f["fixed"]].sort_values("t")
    g = f.groupby("id")["x_unwrapped"]
    return ((g.last() - g.first()) / result.scene.particles.diameter).to_numpy()
