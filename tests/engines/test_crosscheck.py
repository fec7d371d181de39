"""`bedload crosscheck --quick`: every suite in every code, within its tolerances, and the
summary.json the validation report reads (bedload.formats.CROSSCHECK_SCHEMA). One run
(module-scoped, a few minutes on 2 cores), many checks of what it wrote."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from bedload.crosscheck.runner import SUITE_MODULES
from bedload.crosscheck.tolerances import ROWS
from bedload.formats import CROSSCHECK_SCHEMA, STATUSES
from support.engines import need

pytestmark = pytest.mark.engine

CODES = ("native", "yade", "liggghts")
RECORD_KEYS = {"suite", "test", "case", "quantity", "code", "value", "reference",
               "reference_kind", "error", "tolerance", "tolerance_name", "status", "law",
               "explained_by", "rows_detail", "dt", "dt_error", "scene_hash", "unit", "note"}
CELL_KEYS = {"case", "code", "kn", "dt", "dt_crit", "dt_over_crit", "limiting_mode",
             "predicted", "observed", "reason", "agreement", "status"}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    for engine in ("yade", "liggghts"):
        need(engine)
    out = tmp_path_factory.mktemp("crosscheck")
    proc = subprocess.run([sys.executable, "-m", "bedload.cli", "crosscheck", "--quick",
                           "--out", str(out)], capture_output=True, text=True, timeout=900)
    summary = json.loads((out / "summary.json").read_text())
    return proc, summary, out


def test_quick_crosscheck_passes_its_tolerances(quick):
    proc, summary, _ = quick
    print(proc.stdout[-3000:])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert summary["passed"] and summary["counts"]["fail"] == 0
    assert "PASSED" in proc.stdout
    assert summary["counts"]["pass"] > 100


def test_every_suite_ran_every_code(quick):
    _, summary, _ = quick
    assert summary["schema"] == CROSSCHECK_SCHEMA and summary["quick"] is True
    assert tuple(summary["codes"]) == CODES
    assert set(summary["suites"]) == set(SUITE_MODULES)
    for name, suite in summary["suites"].items():
        assert set(suite["codes"]) == set(CODES), name
        assert suite["passed"] and suite["wall_s"] > 0
    assert {r["code"] for r in summary["runs"]} == set(CODES)
    assert all(r["status"] in ("finished", "blown-up", "failed") for r in summary["runs"])
    assert set(summary["engine_versions"]) == set(CODES)


def test_records_follow_the_schema(quick):
    _, summary, _ = quick
    for r in summary["records"]:
        assert RECORD_KEYS <= set(r), set(RECORD_KEYS) - set(r)
        assert r["status"] in STATUSES
        assert set(r["explained_by"]) <= set(ROWS)
        if r["tolerance"] is not None and r["status"] == "pass":
            assert r["error"] <= r["tolerance"]
        if r["code"] == "native":
            assert r["explained_by"] == []  # the model has nothing to explain
    for name in {r["tolerance_name"] for r in summary["records"]} - {None}:
        assert summary["tolerance_reasons"][name]["reason"]


def test_differences_are_bounded_by_rows(quick):
    """LIGGGHTS spins a disk-inertia grain as a sphere: against the scene's law its
    rebound spin differs, the record names the inertia row, and its bound (the difference
    of the two inertias' closed forms) is what lets it pass: without it the record
    would fail."""
    _, summary, _ = quick
    spin = [r for r in summary["records"] if r["code"] == "liggghts"
            and r["quantity"] == "rebound spin R w' / vn" and r["law"] == "scene"]
    assert spin and all(r["status"] == "pass" and "inertia" in r["explained_by"]
                        for r in spin)
    assert all(r["error"] > r["tolerance_base"] for r in spin)
    own = [r for r in summary["records"] if r["code"] == "liggghts"
           and r["quantity"] == "rebound spin R w' / vn" and r["law"] == "own"]
    assert own and all(r["status"] == "pass" for r in own)


def test_stiffness_cells_beside_the_check(quick):
    _, summary, _ = quick
    cells = summary["cells"]
    assert {c["code"] for c in cells} == set(CODES)
    for c in cells:
        assert CELL_KEYS <= set(c)
        # from evidence: no crash, time-out or short frames counts as a blow-up
        assert c["observed"] in ("stable", "inaccurate", "blew-up")
        assert c["agreement"] != "unsafe"
        if c["observed"] == "blew-up":
            assert c["reason"]
    paper = [c for c in cells if c["case"] == "paper-dt-2e-5"]
    assert len(paper) == 3 and all(c["predicted"] == "unstable" and c["observed"] == "blew-up"
                                   for c in paper)
    stable = [c for c in cells if c["fraction"] == 0.5]
    assert stable and all(c["observed"] == "stable" for c in stable)
    # the map's columns are modes, not kn: one kn throughout
    grid = [c for c in cells if c["fraction"] is not None]
    assert len({c["kn"] for c in grid}) == 1 and len({c["mode"] for c in grid}) >= 2


def test_stiffness_boundary_is_located_in_every_code(quick):
    _, _, out = quick
    import pandas as pd
    boundary = pd.read_csv(out / "stiffness" / "boundary.csv")
    assert set(boundary["code"]) == set(CODES)
    assert (boundary["bisection"] == "located").all()
    assert ((boundary["hi"] / boundary["lo"]) <= 1.02 + 1e-12).all()
    # the check is never unsafe by more than the bisection's bracket
    assert (boundary["ratio"] >= 1 / 1.02).all() and (boundary["status"] == "pass").all()


def test_tables_and_figures_are_written(quick):
    _, summary, out = quick
    for name, suite in summary["suites"].items():
        files = suite["files"]
        assert any(f.endswith(".csv") for f in files), name
        assert any(f.endswith(".png") for f in files) and any(f.endswith(".svg") for f in files)
        for f in files:
            assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    for table in ("records.csv", "runs.csv", "cells.csv"):
        assert (Path(out) / table).stat().st_size > 0
