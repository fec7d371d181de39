"""Builds the report: collects the inputs, makes every section, renders the page."""

from __future__ import annotations

from pathlib import Path

from ..errors import ReportError, RunDirError
from ..results import atomic_write
from .inputs import collect
from .render import render
from .sections import ORDER, TITLES, checks, dashboard


def sections(inputs) -> list:
    """The sections of ORDER, in its order; the dashboard is given every other section's
    checks and titles."""
    return [dashboard.build(inputs, checks(inputs), TITLES) if m is dashboard
            else m.build(inputs) for m in ORDER]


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
