"""The tolerances of the cross-check, read from their one data file
(`bedload.data.crosscheck_tolerances()`), and the judgement of one comparison.

Each entry names how its error is measured and why the tolerance is what it is:

    value      the tolerance
    error      "relative" |code - reference| / |reference|, "absolute" |code - reference|,
               "normalised" |code - reference| / a scale the suite gives (e.g. the
               change the quantity undergoes in the impact), or "bound": the reference
               is an upper bound, max(0, code - reference) / |reference|
    scaled_by  optional: the tolerance is value times a number of the case (e.g.
               "omega_dt", the contact's omega_0 dt)
    row        optional: the row of the engines' equivalence table whose approximation
               the tolerance allows for (named in the output where that row is not exact)
    rows       optional: rows the quantity depends on through the law itself
    bounds     one table per row of `rows`: what that row may change of the quantity,
               `value` in the tolerance's own units or (`error = "relative"`) as a
               fraction of |reference|, or "case": a number the suite computes for each
               case in the tolerance's units (the difference of two closed forms, say),
               and the `reason` (how it was derived or measured)
    reason     the physics or numerics behind the value

A comparison passes when its error is within the tolerance plus the bounds of the rows it
names that are neither exact nor unused for the engine and scene; otherwise it fails.
There is no third verdict: a row whose effect has no bound cannot be named.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field

from ..engines import equivalence_rows
from ..errors import BedloadError

ERRORS = ("relative", "absolute", "normalised", "bound")
KEYS = {"value", "error", "scaled_by", "row", "rows", "bounds", "reason", "unit"}
BOUND_KEYS = {"value", "error", "reason"}
BOUND_ERRORS = ("same", "relative")  # the tolerance's units, or a fraction of |reference|
ROWS = equivalence_rows()


class ToleranceError(BedloadError):
    """The tolerance file is malformed, or a suite asked for an entry it lacks."""


@dataclass(frozen=True)
class Tolerance:
    name: str
    value: float
    error: str
    reason: str
    scaled_by: str | None = None
    row: str | None = None
    rows: tuple = ()
    unit: str = ""
    bounds: dict = field(default_factory=dict)  # row -> RowBound

    def limit(self, scale: float | None = None) -> float:
        if self.scaled_by is None:
            return self.value
        if scale is None:
            raise ToleranceError(f"tolerance '{self.name}' is scaled by {self.scaled_by}; "
                                 f"the suite gave no value for it")
        return self.value * scale

    def deviation(self, value: float, reference: float, norm: float | None = None) -> float:
        """The signed error, in the units of the tolerance."""
        diff = value - reference
        if self.error == "absolute":
            return diff
        if self.error in ("relative", "bound"):
            return diff / abs(reference) if reference != 0 else (0.0 if diff == 0 else
                                                                 math.copysign(math.inf, diff))
        if norm is None or not abs(norm) > 0:
            raise ToleranceError(f"tolerance '{self.name}' is normalised; the suite gave no "
                                 f"scale")
        return diff / abs(norm)

    def measure(self, value: float, reference: float, norm: float | None = None) -> float:
        """The error judged: |deviation|, or for a bound only what exceeds it."""
        dev = self.deviation(value, reference, norm)
        return max(0.0, dev) if self.error == "bound" else abs(dev)


    def bound(self, row: str, reference: float, norm: float | None = None,
              scale: float | None = None, case: dict | None = None) -> float:
        """What row `row` may add to the error, in the tolerance's units; `case` holds the
        suite's numbers for the bounds given as "case"."""
        b = self.bounds[row]
        if b.value is None:
            if not case or row not in case:
                raise ToleranceError(f"tolerance '{self.name}': the bound of row '{row}' "
                                     f"comes from the case; the suite gave none")
            return float(case[row])
        if b.error == "same":
            return b.value * (scale if self.scaled_by is not None and scale is not None
                              else 1.0)
        if self.error in ("relative", "bound"):
            return b.value
        if self.error == "absolute":
            return b.value * abs(reference)
        return b.value * abs(reference) / abs(norm) if norm else math.inf


@dataclass(frozen=True)
class RowBound:
    value: float | None  # None: the suite computes it for each case
    error: str
    reason: str


@dataclass
class Tolerances:
    entries: dict = field(default_factory=dict)
    source: str = ""

    def __getitem__(self, name: str) -> Tolerance:
        try:
            return self.entries[name]
        except KeyError:
            raise ToleranceError(f"no tolerance '{name}' in {self.source}") from None


def _entry(name: str, table: dict) -> Tolerance:
    unknown = set(table) - KEYS
    if unknown:
        raise ToleranceError(f"tolerance '{name}': unknown key(s) {', '.join(sorted(unknown))}")
    for key in ("value", "error", "reason"):
        if key not in table:
            raise ToleranceError(f"tolerance '{name}': '{key}' is required")
    if table["error"] not in ERRORS:
        raise ToleranceError(f"tolerance '{name}': error must be one of {', '.join(ERRORS)}")
    rows = tuple(table.get("rows", ()))
    for row in rows + ((table["row"],) if "row" in table else ()):
        if row not in ROWS:
            raise ToleranceError(f"tolerance '{name}': '{row}' is not a row of the "
                                 f"equivalence table")
    value = float(table["value"])
    if not value >= 0:
        raise ToleranceError(f"tolerance '{name}': value must be >= 0")
    bounds = {row: _bound(name, row, b) for row, b in table.get("bounds", {}).items()}
    if set(bounds) != set(rows):
        raise ToleranceError(f"tolerance '{name}': every row of 'rows' needs a bound, and "
                             f"only those (rows {', '.join(rows) or 'none'}; bounds "
                             f"{', '.join(bounds) or 'none'})")
    return Tolerance(name=name, value=value, error=table["error"], reason=table["reason"],
                     scaled_by=table.get("scaled_by"), row=table.get("row"), rows=rows,
                     unit=table.get("unit", ""), bounds=bounds)


def _bound(name: str, row: str, table) -> RowBound:
    where = f"tolerance '{name}', bound of row '{row}'"
    if not isinstance(table, dict) or set(table) - BOUND_KEYS or \
            not {"value", "reason"} <= set(table):
        raise ToleranceError(f"{where}: a table of value, reason and optional error")
    error = table.get("error", "same")
    if error not in BOUND_ERRORS:
        raise ToleranceError(f"{where}: error must be one of {', '.join(BOUND_ERRORS)}")
    if table["value"] == "case":
        return RowBound(value=None, error=error, reason=table["reason"])
    value = float(table["value"])
    if not value >= 0:
        raise ToleranceError(f"{where}: value must be >= 0 or \"case\"")
    return RowBound(value=value, error=error, reason=table["reason"])


def load(path=None) -> Tolerances:
    """The tolerances of `path` (default: the shipped file), keyed "suite.quantity"."""
    from ..data import crosscheck_tolerances
    path = crosscheck_tolerances() if path is None else path
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ToleranceError(f"cannot read the tolerances {path}: {exc}") from None
    entries = {}
    for suite, table in data.items():
        for key, entry in table.items():
            entries[f"{suite}.{key}"] = _entry(f"{suite}.{key}", entry)
    return Tolerances(entries, source=str(getattr(path, "name", path)))


def not_exact(table: dict | None, rows) -> list[dict]:
    """The rows of an equivalence table (resolved for a scene) that are neither exact nor
    unused: {row, treatment, how} each."""
    if table is None:
        return []
    return [dict(row=r, treatment=table[r]["treatment"], how=table[r]["how"]) for r in rows
            if r in table and table[r]["treatment"] not in ("exact", "unused")]


def judge(tol: Tolerance, value: float, reference: float, table: dict | None,
          norm: float | None = None, scale: float | None = None,
          dt_error: float | None = None, own_law: bool = False,
          case_bounds: dict | None = None) -> dict:
    """The verdict of one comparison, pass or fail: the error against the tolerance plus
    the bounds of the law's rows that are not exact for the engine and scene. `table` is
    the engine's equivalence table resolved for the scene (None for the native model,
    which is the model). `own_law`: the reference is the exact result of the code's own
    law, so no row of the law can add to the difference. `case_bounds`: {row: bound}
    for the rows whose bound the case computes."""
    error = tol.measure(value, reference, norm)
    base = tol.limit(scale)
    law = [] if own_law else not_exact(table, tol.rows)
    for r in law:
        r["bound"] = float(tol.bound(r["row"], reference, norm, scale, case_bounds))
        r["bound_reason"] = tol.bounds[r["row"]].reason
    allowed = not_exact(table, [tol.row] if tol.row else [])
    limit = base + sum(r["bound"] for r in law)
    within = error <= limit
    note = ""
    # the step's own error is judged against the code's own law: against the scene's, the
    # same change of the result reads in another law's units (its norm), and the own-law
    # record of the case already holds the step to its tolerance
    if dt_error is not None and dt_error > base and (own_law or table is None):
        within = False
        note = (f"the time-step error {dt_error:.3g} (from a dt halving) exceeds the "
                f"tolerance {base:.3g}")
    named = law + allowed
    return dict(error=float(error), tolerance=float(limit), tolerance_base=float(base),
                tolerance_name=tol.name, error_kind=tol.error,
                status="pass" if within else "fail", explained_by=[r["row"] for r in named],
                rows_detail=named, dt_error=dt_error, judge_note=note)
