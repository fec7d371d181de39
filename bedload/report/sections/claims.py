"""The paper's claims: every checkable sentence of the paper as the analysis
judged it (bedload.analysis.claims), with its verdict: holds, does not hold (each by two
errors or more), undecided (between, or where the measurement cannot decide: a sweep's
single seed, a result without contact starts between frames, its note says which), not
measured (the quantity is undefined), built into the model (the model makes it true
wherever grains move: the measurement's own verdict stands beside it). First the
sweeps' judgement on the seeds' means over all their cases (sweep_claims.csv, the
trends included), then every analysed run's own (claims.csv; a run judges no trend)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..cases import shown
from ...analysis.claims import BUILT_IN
from ..inputs import VERDICTS
from ..page import Cell, Details, Missing, Section, Table, Text, num, pm

ANCHOR = "claims"
TITLE = "The paper's claims"
VERDICT_CSS = {"holds": "pass", "does not hold": "fail", "undecided": "warn",
               "not measured": "", BUILT_IN: ""}
OPTIONAL = ("paper_value", "comparison", "tolerance", "measured_err", "margin",
            "measured_verdict", "cases_measured", "note", "built_in", "reading", "sentence")


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "Each claim of the paper as the analysis judged it: the case (tau*, or "
                      "the range of a trend), the quantity, the paper's value and comparison, "
                      "the measured value with its error, the margin in errors from the edge "
                      "of the claim's band (positive inside), and the verdict: holds or does "
                      "not hold by two errors or more, undecided between or where the "
                      "measurement cannot decide (one seed, no contact starts between "
                      "frames: the note says), not measured where the quantity is "
                      "undefined, built into the model where the model makes the sentence "
                      "true wherever grains move (the measured verdict beside it). A claim "
                      "the model does not reproduce reads 'does not hold', with the value "
                      "measured. Every claim has a constructed input on which it must not "
                      "hold (tests/unit/test_claims_counterfactual.py).")
    sweeps = inputs.sweep_claims
    runs = [_complete(r.analysis.claims).assign(code=r.code, run=shown(r.dir, inputs.roots))
            for r in inputs.runs if r.analysis and r.analysis.claims is not None]
    if sweeps is None and not runs:
        return section.add(Missing("the paper's claims judged on the runs (claims.csv of "
                                   "bedload analyze, sweep_claims.csv of bedload sweep)",
                                   "bedload sweep --out DIR  (or bedload analyze RUN_DIR)"))
    if sweeps is not None:
        section.add(*_sweep_tables(_complete(sweeps), inputs.roots))
    else:
        section.add(Missing("the claims on the seeds' means over the cases, trends included "
                            "(sweep_claims.csv)", "bedload sweep --out DIR"))
    if runs:
        claims = pd.concat(runs, ignore_index=True)
        section.add(Text(f"Every analysed run's own claims: {_counts(claims)}."),
                    Details(f"The claims of each of the {claims['run'].nunique()} analysed "
                            f"runs ({len(claims)} rows)", [_table(claims, "run")]))
    return section


def _complete(claims: pd.DataFrame) -> pd.DataFrame:
    out = claims.copy()
    for column in OPTIONAL:
        if column not in out:
            out[column] = ""
    return out


def _sweep_tables(claims: pd.DataFrame, roots) -> list:
    blocks = []
    for source, g in claims.groupby("source", sort=False):
        where = shown(Path(source).parent, roots)
        blocks.append(Text(f"{where} (the seeds' means over its cases): {_counts(g)}."))
        blocks.append(_table(g.rename(columns={"engine": "code"}), None,
                             f"The claims judged by the sweep, {where}"))
    return blocks


def _counts(claims: pd.DataFrame) -> str:
    verdicts = list(VERDICTS) + [v for v in (BUILT_IN,) if v not in VERDICTS]
    return ", ".join(f"{int((claims['verdict'] == v).sum())} {v}" for v in verdicts)


def _table(claims: pd.DataFrame, extra: str | None, caption: str = "") -> Table:
    rows = []
    for r in claims.to_dict("records"):
        rows.append([r["id"], f"{r['case']}" + (f" (measured at {r['cases_measured']})"
                                               if _given(r["cases_measured"]) else ""),
                     r["quantity"], _paper(r), r["code"], _measured(r), num(r["margin"], 3),
                     Cell(r["verdict"], VERDICT_CSS.get(r["verdict"], "")),
                     r["measured_verdict"] if _given(r["measured_verdict"])
                     and r["measured_verdict"] != r["verdict"] else "",
                     *([r[extra]] if extra else []),
                     Cell(" ".join(str(r[k]) for k in ("reading", "note") if _given(r[k]))
                          + (f" Built into the model: {r['built_in']}."
                             if _given(r["built_in"]) else ""), "prose"),
                     Cell(str(r["sentence"]), "prose")])
    return Table(["claim", "tau*", "quantity", "the paper", "code", "measured",
                  "margin (errors)", "verdict", "the measurement alone",
                  *([extra] if extra else []), "read as", "the paper's sentence"], rows, caption)


def _given(value) -> bool:
    return isinstance(value, str) and bool(value) or (not isinstance(value, str)
                                                      and value == value)


def _paper(r: dict) -> str:
    """The claim's comparison in symbols: ~ value +- tolerance, > value, < value, or the
    trend's direction."""
    comparison, value = r["comparison"], num(r["paper_value"])
    if comparison == "approx":
        return f"{value} ± {num(r['tolerance'])}"
    return {"greater": f"> {value}", "less": f"< {value}"}.get(comparison, comparison)


def _measured(r: dict) -> str:
    value, err = r["measured"], r["measured_err"]
    if isinstance(value, str) or value != value:
        return "" if value != value else value
    return pm(value, err if isinstance(err, float) else None)
