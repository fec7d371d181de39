"""The dashboard: one row per verification test of the other sections (the known answers,
check's verdicts, the cross-code comparisons, the two measures of q*: each section's
`checks`, gathered by bedload.report.sections.checks), with its reference, tolerance,
the error of each code and pass or fail, linked to the section that shows it."""

from __future__ import annotations

from ..figures import ordered
from ..page import Cell, Missing, Section, Table, verdict

ANCHOR = "dashboard"
TITLE = "Dashboard"


def build(inputs, checks: list, titles: dict) -> Section:
    """The table of `checks` (Check rows), each linked to its section by `titles`
    ({anchor: title})."""
    section = Section(ANCHOR, TITLE,
                      "Every verification test of this report on one line: what is tested, "
                      "against what, the tolerance, each code's error, and pass or fail. "
                      "The first column links to the section with the details.")
    if not checks:
        return section.add(Missing("verification results (work-precision, extreme cases, "
                                   "cross-checks, analysed transport)",
                                   "bedload validate [--quick]"))
    codes = ordered(c for k in checks for c in k.errors)
    rows = [[Cell(c.quantity, href=c.href or f"#{c.anchor}"), c.reference, c.tolerance,
             *[c.errors.get(code, "") for code in codes], verdict(c.passed),
             Cell(titles.get(c.anchor, c.anchor), href=f"#{c.anchor}")] for c in checks]
    passed = sum(c.passed is True for c in checks)
    failed = sum(c.passed is False for c in checks)
    return section.add(Table(["test", "reference", "tolerance", *[f"error: {c}" for c in codes],
                              "result", "section"], rows,
                             f"{passed} pass, {failed} fail, "
                             f"{len(checks) - passed - failed} not decided"))
