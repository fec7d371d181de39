"""Builds the report: collects the inputs, makes every section, renders the page."""

from __future__ import annotations

from pathlib import Path

from ..errors import ReportError, RunDirError
from ..results import atomic_write
from .inputs import collect
from .render import render
from .sections import (claims, crosscode, dashboard, equivalence, paper_figures,
                       performance, runs, stability, transport, work_precision)

# page order; the dashboard (second) is built last, as it gathers the others' checks
BEFORE = (runs,)
AFTER = (stability, work_precision, equivalence, crosscode, paper_figures, transport,
         claims, performance)


def sections(inputs) -> list:
    first = [m.build(inputs) for m in BEFORE]
    rest = [m.build(inputs) for m in AFTER]
    titles = {s.anchor: s.title for s in first + rest}
    return first + [dashboard.build(inputs, titles)] + rest


def build_report(paths, out) -> Path:
    """Write the report of everything found under `paths` to the HTML file `out`."""
    out = Path(out)
    if out.is_dir():
        raise ReportError(f"--out {out} is a directory; give the HTML file to write")
    inputs = collect(paths)
    if inputs.empty:
        raise ReportError("nothing to report in " + ", ".join(str(p) for p in paths)
                          + ": no run directory, analysis, cross-check, comparison, bench "
                            "record or campaign output (docs/report.md lists what the report "
                            "reads)")
    html = render(sections(inputs), inputs).encode()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"cannot create {out.parent}: {exc.strerror}") from None
    try:
        atomic_write(out, lambda fh: fh.write(html))
    except RunDirError as exc:  # atomic_write's words, as the report's error
        raise ReportError(str(exc)) from None
    return out
