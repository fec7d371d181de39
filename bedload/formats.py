"""The formats that one part of the package writes and another reads, kept here, below
both, so that the report (bedload.report) reads what the cross-check, `bedload compare`
and `bedload bench` write without importing them (which would load the engines): the
schemas of a cross-check's summary.json and of a comparison.json, the statuses of a
record and the table of each group's worst record (which `bedload crosscheck` prints and
the report shows), and the keys of a bench record."""

from __future__ import annotations

import pandas as pd

CROSSCHECK_SCHEMA = "bedload-crosscheck/1"  # summary.json of `bedload crosscheck`
COMPARE_SCHEMA = "bedload-compare/1"  # comparison.json of `bedload compare`
STATUSES = ("pass", "fail", "info")  # of a record; info: a measured value, no verdict
# `bedload bench --json`: the keys of every record (bedload.bench.Record)
BENCH_COLUMNS = ("case", "code", "n", "steps", "wall_s", "ns_per_particle_step",
                 "state_bytes_per_particle", "peak_rss_mb", "threads")
RANK = {"info": 0, "pass": 1, "fail": 2}  # a group's status is its worst record's
WORST_KEYS = ("suite", "test", "quantity", "code", "law")


def worst(records: pd.DataFrame, keys=WORST_KEYS) -> pd.DataFrame:
    """One row per group of `keys` (the records of summary.json as a table): `n`, the
    worst error over its tolerance (`ratio`: NaN where no record of the group has a
    tolerance; a zero tolerance, a bound or an exact count, gives 0 where met and inf
    where not), `status` (fail, then pass, then info), the counts of each status and
    the equivalence rows named (`rows`)."""
    keys = list(keys)
    if records.empty:
        return pd.DataFrame(columns=keys + ["n", "ratio", "status", *STATUSES, "rows"])
    error, tol = records["error"].astype(float), records["tolerance"].astype(float)
    ratio = (error / tol.where(tol > 0)).fillna(
        error.where(tol.notna() & (error > 0)) * float("inf")).fillna(0.0)
    ratio[tol.isna()] = float("nan")
    rows = []
    for key, group in records.assign(ratio=ratio).groupby(keys, sort=False):
        status = max(group["status"], key=RANK.get)
        rows.append(dict(zip(keys, key), n=len(group), ratio=group["ratio"].max(),
                         status=status, **{s: int((group["status"] == s).sum())
                                           for s in STATUSES},
                         rows=sorted({r for rs in group["explained_by"] for r in rs})))
    return pd.DataFrame(rows)
