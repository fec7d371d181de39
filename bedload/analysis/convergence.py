"""Convergence in the numerical choices: q* against the periodic domain's width (in
columns, the bed as deep) and against the bed's depth (its layers, at the paper's width),
each the seeds' mean with its error (bedload.analysis.stats.seed_mean), and what the
study concludes from them.

- The recommended width of a case is the narrowest whose q*, and every wider one's,
  agrees with the widest's within AGREE combined errors (|q_N - q_wide| <= AGREE
  sqrt(e_N^2 + e_wide^2)); the recommended domain is the widest of the cases'. The
  widest is the reference: a width study cannot see past it.
- The sheared layer reaches the fixed row where deepening the bed changes q*: q* of the
  deepest bed against the shallowest differs by more than AGREE combined errors (a
  bottom the moving grains feel restricts them). Beside it, the lowest loose layer's
  mean streamwise speed over u* (`u_bottom_over_ustar`: the profile's up_over_ustar over
  the grains' centres within 1 d above the lowest bin that holds any, weighted by their
  number), which says how much of the bed creeps.
- A setting's q* error is below TARGET (3 %) of q* or not (`err_ok`).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

AGREE = 2.0  # combined errors within which two q* agree
TARGET = 0.03  # the relative error of q* the study asks of each setting
BOTTOM = 1.0  # d: the lowest loose layer's height from its lowest grain centres


def bottom_speed(profile: pd.DataFrame) -> tuple[float, float]:
    """(u_p / u*, its error) of the lowest loose layer of a profile table (profiles.csv:
    y_over_d, number_density, up_over_ustar, up_over_ustar_err): the number-weighted mean
    over the bins within BOTTOM of the lowest bin that holds grains."""
    held = profile[profile["number_density"] > 0]
    if held.empty:
        return math.nan, math.nan
    low = held[held["y_over_d"] < held["y_over_d"].min() + BOTTOM]
    low = low[np.isfinite(low["up_over_ustar"])]
    w = low["number_density"].to_numpy(float)
    if not len(low) or w.sum() <= 0:
        return math.nan, math.nan
    u = float((w * low["up_over_ustar"]).sum() / w.sum())
    err = low["up_over_ustar_err"].to_numpy(float) if "up_over_ustar_err" in low else \
        np.full(len(low), np.nan)
    return u, float(np.sqrt(((w * err) ** 2).sum()) / w.sum())


def agree(a: float, ea: float, b: float, eb: float) -> bool:
    """Two q* within AGREE combined errors."""
    return abs(a - b) <= AGREE * math.hypot(ea, eb)


def recommended_width(width: pd.DataFrame) -> pd.DataFrame:
    """Per case of the width study (rows of convergence.csv, study "width"): the widest,
    its q*, and the narrowest width that agrees with it together with every wider one
    (module docstring)."""
    out = []
    for case, g in width.groupby("case", sort=False):
        g = g.sort_values("columns")
        wide = g.iloc[-1]
        chosen = int(wide["columns"])
        for r in g.iloc[::-1].itertuples():
            if not agree(r.q_star, r.q_star_err, wide["q_star"], wide["q_star_err"]):
                break
            chosen = int(r.columns)
        out.append(dict(case=case, shields=float(wide["shields"]),
                        widest=int(wide["columns"]), q_star_widest=float(wide["q_star"]),
                        q_star_widest_err=float(wide["q_star_err"]), recommended=chosen))
    return pd.DataFrame(out, columns=["case", "shields", "widest", "q_star_widest",
                                      "q_star_widest_err", "recommended"])


def depth_effect(depth: pd.DataFrame) -> pd.DataFrame:
    """Per case of the depth study (study "depth"): q* of the shallowest and the deepest
    bed, their difference with its error, and whether the sheared layer reaches the
    fixed row (module docstring)."""
    out = []
    for case, g in depth.groupby("case", sort=False):
        g = g.sort_values("layers")
        low, deep = g.iloc[0], g.iloc[-1]
        diff = float(deep["q_star"] - low["q_star"])
        err = math.hypot(deep["q_star_err"], low["q_star_err"])
        out.append(dict(case=case, shields=float(low["shields"]),
                        layers_low=int(low["layers"]), layers_deep=int(deep["layers"]),
                        change=diff, change_err=err,
                        reaches_fixed_row=bool(abs(diff) > AGREE * err),
                        u_bottom_over_ustar=float(low["u_bottom_over_ustar"])))
    return pd.DataFrame(out, columns=["case", "shields", "layers_low", "layers_deep", "change",
                                      "change_err", "reaches_fixed_row",
                                      "u_bottom_over_ustar"])
