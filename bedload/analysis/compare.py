"""Two results compared: profiles bin by bin and scalars, each difference against the
combined statistical error. What the cross-check and the report use.

Profiles are tables with a `y_over_d` column (bin centres; the bins of every analysis sit on
one grid anchored at y/d = 0, so two results share bins) and, for each quantity Q, the
columns Q and Q_err (profiles.csv, collisions.csv, a sweep's seed-averaged profiles).

    bins = compare_profiles(a, b)            # one row per (quantity, bin)
    summary = summarize(bins)                # one row per quantity
    compare_scalars(q_a, err_a, q_b, err_b)  # {"diff", "err", "z"}
    compare_transport(transport_a, transport_b)   # q* by both methods
    compare_analyses(dir_a, dir_b)           # the two on `bedload analyze` outputs
    error_columns(table)                     # the quantities Q of a table (with Q_err)

For each bin: diff = a - b, err = sqrt(a_err^2 + b_err^2 + floor^2 + (relative b)^2),
z = diff / err. A bin
counts (`valid`) where both values and both errors are finite and err > 0. The summary
gives chi2 = sum z^2 over the valid bins, ndof = their number, chi2/ndof (about 1 for
two results that differ only by their statistical errors) and the largest |z| with its
bin. `floor` (per quantity, absolute, in the quantity's unit) adds an error both results
share, such as a stated tolerance, or one an estimate cannot see: a bin every batch of
a run saw the same in (the deep bed) has a jackknife error of 0.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

BIN_COLUMNS = ("quantity", "y_over_d", "a", "a_err", "b", "b_err", "diff", "err", "z", "valid")
SUMMARY_COLUMNS = ("quantity", "bins", "chi2", "ndof", "chi2_ndof", "max_abs_z", "y_max_z",
                   "mean_diff")


def error_columns(table: pd.DataFrame) -> list[str]:
    """The columns of a profile table that carry an error column (Q with Q_err)."""
    return [c for c in table.columns if c != "y_over_d" and not c.endswith("_err")
            and f"{c}_err" in table.columns]


def compare_profiles(a: pd.DataFrame, b: pd.DataFrame, quantities: list[str] | None = None,
                     floor: dict | None = None, relative: float = 0.0) -> pd.DataFrame:
    """a and b bin by bin, for the quantities both tables hold (or those named). Bins
    only one table has are left out. `relative`: a systematic difference the two may
    have, as a fraction of |b|, added to each bin's error in quadrature. Returns one row
    per (quantity, bin): BIN_COLUMNS."""
    floor = floor or {}
    shared = [q for q in (quantities or error_columns(a)) if q in error_columns(b)]
    key_a = np.round(a["y_over_d"].to_numpy(), 6)
    key_b = np.round(b["y_over_d"].to_numpy(), 6)
    common, ia, ib = np.intersect1d(key_a, key_b, return_indices=True)
    parts = []
    for q in shared:
        va, ea = a[q].to_numpy(float)[ia], a[f"{q}_err"].to_numpy(float)[ia]
        vb, eb = b[q].to_numpy(float)[ib], b[f"{q}_err"].to_numpy(float)[ib]
        diff = va - vb
        err = np.sqrt(ea**2 + eb**2 + float(floor.get(q, 0.0)) ** 2 + (relative * vb) ** 2)
        valid = np.isfinite(diff) & np.isfinite(err) & (err > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            z = np.where(valid, diff / np.where(valid, err, 1.0), np.nan)
        parts.append(pd.DataFrame(dict(quantity=q, y_over_d=common, a=va, a_err=ea, b=vb, b_err=eb,
                                       diff=diff, err=err, z=z, valid=valid)))
    if not parts:
        return pd.DataFrame(columns=BIN_COLUMNS)
    return pd.concat(parts, ignore_index=True)


def summarize(bins: pd.DataFrame) -> pd.DataFrame:
    """Per quantity of a compare_profiles table: bins compared, chi2, ndof, chi2/ndof,
    max |z| and the y/d of that bin, and the mean difference over the valid bins."""
    rows = []
    for q, g in bins.groupby("quantity", sort=False):
        v = g[g["valid"].astype(bool)]
        chi2 = float((v["z"] ** 2).sum())
        ndof = len(v)
        k = v["z"].abs().idxmax() if ndof else None
        rows.append(dict(quantity=q, bins=len(g), chi2=chi2, ndof=ndof,
                         chi2_ndof=chi2 / ndof if ndof else math.nan,
                         max_abs_z=float(abs(v.loc[k, "z"])) if ndof else math.nan,
                         y_max_z=float(v.loc[k, "y_over_d"]) if ndof else math.nan,
                         mean_diff=float(v["diff"].mean()) if ndof else math.nan))
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def compare_scalars(a: float, a_err: float, b: float, b_err: float,
                    floor: float = 0.0) -> dict:
    """{"diff": a - b, "err": the combined error, "z": diff / err} (z NaN where err is 0
    or undefined)."""
    diff = a - b
    err = math.sqrt(a_err**2 + b_err**2 + floor**2)
    z = diff / err if err > 0 and math.isfinite(err) else math.nan
    return dict(diff=diff, err=err, z=z)


def compare_transport(a: dict, b: dict) -> pd.DataFrame:
    """q* of two transport.json records, by the flux and by the seam crossings: one row
    per method with a, a_err, b, b_err, diff, err, z."""
    rows = []
    for key in ("q_star", "q_star_crossings"):
        c = compare_scalars(a[key], a[f"{key}_err"], b[key], b[f"{key}_err"])
        rows.append(dict(quantity=key, a=a[key], a_err=a[f"{key}_err"], b=b[key],
                         b_err=b[f"{key}_err"], **c))
    return pd.DataFrame(rows)


def compare_analyses(dir_a, dir_b, tables=("profiles",), floor: dict | None = None):
    """Compare two `bedload analyze` output directories: (bins, summary, transport)."""
    bins = pd.concat([compare_profiles(pd.read_csv(Path(dir_a) / f"{t}.csv"),
                                       pd.read_csv(Path(dir_b) / f"{t}.csv"), floor=floor)
                      for t in tables], ignore_index=True)
    ta = json.loads((Path(dir_a) / "transport.json").read_text())
    tb = json.loads((Path(dir_b) / "transport.json").read_text())
    return bins, summarize(bins), compare_transport(ta, tb)
