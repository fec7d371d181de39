"""What a cross-check leaves in its --out DIR, and the table it prints.

    summary.json   of schema bedload.formats.CROSSCHECK_SCHEMA; the validation report
                   reads it
    records.csv    every comparison (one row per record)
    runs.csv       every run: suite, scene, code, status, wall time, run directory
    cells.csv      the stiffness and time-step map (suite 5)
    <suite>/       the suite's tables (CSV) and figures (PNG and SVG)
    runs/          the run directories (bedload.results format)
"""

from __future__ import annotations

import math
import platform
from datetime import datetime, timezone

import pandas as pd

from ..formats import CROSSCHECK_SCHEMA, STATUSES, worst
from ..results import atomic_write_json


def _clean(value):
    """JSON has no inf or NaN: they are written as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "item"):  # numpy scalars
        return _clean(value.item())
    return value


def summary(ctx, registry, timings: dict, wall_s: float, version: str) -> dict:
    records = [_clean(r) for r in ctx.records]
    cells = [_clean(c) for c in ctx.cells]
    failed_cells = [c for c in cells if c.get("status") == "fail"]
    suites = {}
    for name, seconds in timings.items():
        own = [r for r in records if r["suite"] == name]
        suites[name] = dict(
            number=registry[name].NUMBER, title=registry[name].TITLE, wall_s=seconds,
            counts={s: sum(r["status"] == s for r in own) for s in STATUSES},
            cells=sum(c["suite"] == name for c in cells),
            passed=not any(r["status"] == "fail" for r in own)
            and not any(c["suite"] == name for c in failed_cells),
            codes=sorted({r["code"] for r in own} | {c["code"] for c in cells
                                                     if c["suite"] == name}),
            files=ctx.files.get(name, []))
    versions = {}
    for r in ctx.runs:
        if r["engine_version"]:
            versions.setdefault(r["code"], r["engine_version"])
    skipped = {name: dict(number=registry[name].NUMBER, title=registry[name].TITLE,
                          reason=reason) for name, reason in ctx.skipped.items()}
    extra = {} if ctx.mutant is None else dict(mutated_runs=ctx.mutated)
    return dict(
        schema=CROSSCHECK_SCHEMA, bedload_version=version,
        created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        machine=dict(node=platform.node(), processor=platform.machine(),
                     python=platform.python_version()),
        quick=ctx.quick, codes=list(ctx.codes), engine_versions=versions,
        tolerances=ctx.tolerances.source, wall_s=wall_s,
        setup=ctx.setup or None, skipped=skipped, **extra,
        # over the suites that ran: a skipped suite is not passed, and nothing run is
        # no pass
        passed=bool(suites) and all(s["passed"] for s in suites.values()),
        counts={s: sum(r["status"] == s for r in records) for s in STATUSES},
        suites=suites, records=records, cells=cells, gaps=ctx.gaps,
        runs=[_clean(r) for r in ctx.runs],
        tolerance_reasons={name: dict(value=t.value, error=t.error, scaled_by=t.scaled_by,
                                      row=t.row, rows=list(t.rows), reason=t.reason,
                                      bounds={r: dict(value=b.value, error=b.error,
                                                      reason=b.reason)
                                              for r, b in t.bounds.items()})
                           for name, t in ctx.tolerances.entries.items()})


def write(ctx, summary: dict):
    atomic_write_json(ctx.out / "summary.json", summary)
    flat = [{k: (";".join(v) if k == "explained_by" else v) for k, v in r.items()
             if k != "rows_detail"} for r in summary["records"]]
    pd.DataFrame(flat).to_csv(ctx.out / "records.csv", index=False)
    pd.DataFrame(summary["runs"]).to_csv(ctx.out / "runs.csv", index=False)
    if summary["cells"]:
        pd.DataFrame(summary["cells"]).to_csv(ctx.out / "cells.csv", index=False)


def table(summary: dict) -> str:
    """One line per suite, test, quantity and code: cases, the worst error against its
    tolerance, the status (fail > pass > info) and the rows named."""
    lines = []
    if summary["records"]:
        head = f"{'suite':<15}{'test':<17}{'quantity':<38}{'code':<9}{'law':<6}{'n':>4}" \
               f"{'worst err/tol':>14}  status    rows"
        lines.append(head)
        for g in worst(pd.DataFrame(summary["records"])).itertuples():
            lines.append(f"{g.suite:<15}{g.test[:16]:<17}{g.quantity[:37]:<38}{g.code:<9}"
                         f"{g.law:<6}{g.n:>4}"
                         f"{'' if pd.isna(g.ratio) else f'{g.ratio:14.3g}':>14}"
                         f"  {g.status:<9} {','.join(g.rows)}")
    if summary["cells"]:
        cells = pd.DataFrame(summary["cells"])
        lines.append("")
        lines.append(f"stiffness and time step: {len(cells)} cells, "
                     + ", ".join(f"{k} {v}" for k, v in cells["observed"].value_counts().items())
                     + f"; against bedload check: "
                     + ", ".join(f"{k} {v}" for k, v in cells["agreement"].value_counts().items()))
    for g in summary["gaps"]:
        lines.append(f"gap [{g['suite']}/{g['test']}] {g['what']}: {g['why']}")
    skipped = summary.get("skipped") or {}
    for name, s in skipped.items():
        lines.append(f"skipped [{name}] (not passed): {s['reason']}")
    setup = summary.get("setup") or {}
    if setup.get("hash"):
        lines.append(f"setup: the scene {setup['scene']} (hash {setup['hash']})")
    counts = summary["counts"]
    ran = len(summary["suites"])
    verdict = "PASSED" if summary["passed"] else "FAILED" if ran else "NOTHING RUN"
    lines.append(f"{counts['pass']} passed, {counts['fail']} failed, {counts['info']} "
                 f"shown; {verdict}"
                 + (f" ({ran} suite{'' if ran == 1 else 's'} ran; {len(skipped)} "
                    f"skipped, not passed: "
                    f"{', '.join(skipped)})" if skipped else "")
                 + f" in {summary['wall_s']:.0f} s")
    return "\n".join(lines)
