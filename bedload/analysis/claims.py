"""The paper's claims, checked: reference/claims.csv holds every checkable sentence of
Gotoh & Sakai (2000) as a record (id, quantity, case, comparison, value, tolerance,
reading, sentence); this module measures each quantity on an analysis and says whether
the claim holds.

`case` is one tau* or a range "lo..hi" (the claim applies to every case measured in it);
`comparison` is approx (within value +- tolerance), greater, less (than value), or
increasing / decreasing (from each measured case of the range to the next). The measured
value of a range claim is that of its worst case (or pair of cases).

Verdicts: the margin is the distance of the measured value from the edge of the claim's
band in units of its error (positive inside). "holds" where it lies inside by at least
SIGNIFICANCE errors, "does not hold" where it lies outside by as much, "undecided"
between, "not measured" where the quantity is undefined (nothing moved, no drag) or its
cases were not run. A value exactly on the edge of a strict comparison (greater, less, a
trend) with no error does not hold: 0 is not greater than 0. A measurement that cannot
decide carries a note and leaves its claim "undecided" whatever its margin: a collision
quantity of a result without the contact starts between frames (the engines), a sweep's
value from one seed (no seed spread: bedload.sweep). A claim whose `built_in` column
says why the model makes it true wherever grains move is "built into the model"; the
verdict its measurement alone would give is `measured_verdict`. Nothing here is tuned
to make a claim hold; tests/unit/test_claims_counterfactual.py gives every claim an
input on which it holds and one on which it must not.

The quantities themselves, and their errors: bedload.analysis.quantities.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .. import data

SIGNIFICANCE = 2.0  # errors: a verdict needs the value this far from the band's edge
BUILT_IN = "built into the model"
# claims.csv: the reference record's value is the paper's; `holds` is verdict == "holds"
COLUMNS = ("id", "quantity", "case", "comparison", "tolerance", "paper_value", "measured",
           "measured_err", "margin", "verdict", "measured_verdict", "cases_measured", "note",
           "built_in", "reading", "sentence")


def table() -> pd.DataFrame:
    """The claims of reference/claims.csv."""
    with data.claims_file().open() as fh:
        return pd.read_csv(fh, dtype={"case": str})


def _cases(case: str):
    lo, _, hi = case.partition("..")
    return float(lo), float(hi or lo)


def _margin(comparison, m, err, value, tolerance):
    """Signed distance of m from the edge of the claim's band, in errors (+inside)."""
    if comparison == "approx":
        distance = tolerance - abs(m - value)
    elif comparison in ("greater", "increasing"):
        distance = m - value
    else:
        distance = value - m
    if err > 0:
        return distance / err
    if distance:
        return math.copysign(math.inf, distance)
    return 0.0 if comparison == "approx" else -math.inf  # 0 is not greater than 0


def _verdict(margin):
    if np.isnan(margin):
        return "not measured"
    if margin >= SIGNIFICANCE:
        return "holds"
    if margin <= -SIGNIFICANCE:
        return "does not hold"
    return "undecided"


def evaluate(measurements: pd.DataFrame, claims: pd.DataFrame | None = None) -> pd.DataFrame:
    """Judge the claims on measurements (quantity, case, value, err, for one code; several
    cases for the trend claims). A claim is evaluated where at least one measured case
    lies in its range (two for a trend; the others are left out); returns claims.csv's
    rows."""
    claims = table() if claims is None else claims
    if "built_in" not in claims:
        claims = claims.assign(built_in="")
    claims = claims.assign(built_in=claims["built_in"].astype(object).fillna("").astype(str))
    notes = measurements["note"].astype(object).fillna("").astype(str) \
        if "note" in measurements else \
        pd.Series("", index=measurements.index)
    rows = []
    for claim in claims.itertuples(index=False):
        lo, hi = _cases(claim.case)
        m = measurements[(measurements["quantity"] == claim.quantity)
                         & (measurements["case"] >= lo - 1e-9)
                         & (measurements["case"] <= hi + 1e-9)].sort_values("case")
        trend = claim.comparison in ("increasing", "decreasing")
        row = dict(claim._asdict(), measured=np.nan, measured_err=np.nan, margin=np.nan,
                   cases_measured=" ".join(f"{c:g}" for c in m["case"]))
        blockers = sorted({n for n in notes[m.index] if n})
        if len(m) < (2 if trend else 1):
            continue  # a trend needs two of its cases; one run alone judges no trend
        values, errors = m["value"].to_numpy(), np.nan_to_num(m["err"].to_numpy())
        if trend:
            values = np.diff(values)
            errors = np.hypot(errors[1:], errors[:-1])
        margins = [_margin(claim.comparison, v, e, claim.value, claim.tolerance)
                   if np.isfinite(v) else np.nan for v, e in zip(values, errors)]
        if any(np.isnan(margins)):
            worst = int(np.flatnonzero(np.isnan(margins))[0])
            note = "undefined for a case (e.g. nothing moves, or no drag or collisions)"
        else:
            worst = int(np.argmin(margins))
            note = ""
        measured_verdict = _verdict(margins[worst])
        verdict = measured_verdict
        if blockers and verdict != "not measured":
            verdict, note = "undecided", "; ".join([note] * bool(note) + blockers)
        if claim.built_in:
            verdict = BUILT_IN
        row.update(measured=values[worst], measured_err=errors[worst] or np.nan,
                   margin=margins[worst], verdict=verdict, measured_verdict=measured_verdict,
                   note=note)
        rows.append(row)
    table_ = pd.DataFrame(rows, columns=COLUMNS[:5] + ("value",) + COLUMNS[6:])
    return table_.rename(columns={"value": "paper_value"}).assign(
        holds=table_["verdict"] == "holds")[list(COLUMNS) + ["holds"]]
