"""The report's sections. ORDER is the one list of them: the page shows them in its
order and numbers them by their place in it, the dashboard gathers its rows from the
`checks(inputs)` of those that have one, and bedload.campaign.check reads the page in
the same order. Each module has its ANCHOR (the section's id on the page), its TITLE,
and `build(inputs)`, which returns its Section; the dashboard's `build` takes the
others' checks and titles as well. A section added to the report is a module here and
its place in ORDER (docs/report.md lists the sections in this order: a test holds it)."""

from . import (claims, crosscode, dashboard, equivalence, measured, paper_figures, performance,
               runs, stability, transport, work_precision)

ORDER = (runs, dashboard, stability, work_precision, equivalence, crosscode, paper_figures,
         transport, measured, claims, performance)
ANCHORS = tuple(m.ANCHOR for m in ORDER)
TITLES = {m.ANCHOR: m.TITLE for m in ORDER}


def number(anchor: str) -> int:
    """The number the page gives the section `anchor` (the first is 1)."""
    return ANCHORS.index(anchor) + 1


def checks(inputs) -> list:
    """The dashboard's rows: the checks of every section that has any, in page order."""
    return [c for m in ORDER if hasattr(m, "checks") for c in m.checks(inputs)]
