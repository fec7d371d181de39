"""Section 9, the paper's claims: every checkable sentence of the paper as the analysis
judged it (claims.csv of each analysed run), one row per claim, each code's measured
value beside it, holds or not."""

from __future__ import annotations

import pandas as pd

from ..cases import shown
from ..page import Cell, Missing, Section, Table, num, pm

ANCHOR = "claims"


def build(inputs) -> Section:
    section = Section(ANCHOR, "The paper's claims",
                      "Each claim of the paper (claims.csv of `bedload analyze`): the case, "
                      "the quantity, the paper's value and comparison, and for each code the "
                      "measured value with its error and whether the claim holds. A claim "
                      "the model does not reproduce reads 'does not hold', with the value "
                      "measured.")
    tables = [r.analysis.claims.assign(code=r.code, run=shown(r.dir, inputs.roots))
              for r in inputs.runs if r.analysis and r.analysis.claims is not None]
    if not tables:
        return section.add(Missing("the paper's claims checked on the runs (claims.csv)",
                                   "bedload analyze RUN_DIR  (or bedload sweep --out DIR)"))
    claims = pd.concat(tables, ignore_index=True)
    for column in ("paper_value", "comparison", "tolerance", "measured_err", "sentence"):
        if column not in claims:
            claims[column] = ""
    rows = []
    for (claim_id, case), g in claims.groupby(["id", "case"], sort=False):
        first = g.iloc[0]
        for r in g.itertuples():
            holds = str(r.holds).strip().lower() in ("true", "1", "holds", "yes")
            rows.append([claim_id, case, first["quantity"], f"{first['comparison']} "
                         f"{num(first['paper_value'])}".strip(), num(first["tolerance"]),
                         r.code, pm(r.measured, r.measured_err)
                         if isinstance(r.measured, float) else str(r.measured),
                         Cell("holds" if holds else "does not hold", "pass" if holds else "fail"),
                         r.run, first["sentence"]])
    held = sum(1 for row in rows if row[7].css == "pass")
    return section.add(Table(["claim", "case", "quantity", "the paper", "tolerance", "code",
                              "measured", "verdict", "run", "the paper's sentence"], rows,
                             f"{held} of {len(rows)} claim-runs hold"))
