"""What the report reads: the directories given to `bedload report`, searched for the
outputs of `bedload run`, `analyze`, `sweep`, `crosscheck`, `compare`, `bench --json` and
of the campaign's own stages. The file names, keys and columns are the input contract of
docs/report.md; a file that breaks it is named in the report, not fatal.

A cross-check's own run directories (its runs/) are its business: the report shows them
through its summary.json, not as runs of their own.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..errors import BedloadError, ReportError
from ..formats import BENCH_COLUMNS, COMPARE_SCHEMA, CROSSCHECK_SCHEMA
from ..results import STREAMS, open_result
from ..scene import Scene, load_scene

# -- the contract ---------------------------------------------------------------------
TRANSPORT = "transport.json"
TRANSPORT_KEYS = ("q_star", "q_star_err", "q_star_crossings", "q_star_crossings_err",
                  "t_from", "t_to", "block_s")
# analysis tables: the columns every row must have (the quantity columns are optional,
# each with its `_err`; a figure whose columns are absent says so)
ANALYSIS_TABLES = {
    "profiles": ("profiles.csv", ("y_over_d",)),
    "modes": ("modes.csv", ("mode", "definition", "thickness_over_d")),
    "collisions": ("collisions.csv", ("y_over_d",)),
    "claims": ("claims.csv", ("id", "case", "quantity", "measured", "verdict")),
    "bed_profile": ("bed.csv", ("y_over_d",)),  # the packed bed's profile (bed.py)
}
VERDICTS = ("holds", "does not hold", "undecided", "not measured")  # of a claim
BED = "bed.json"  # the packed bed (bedload.analysis.bed), beside transport.json
BED_KEYS = ("preparation", "n_loose", "psi6_mean", "crystalline_fraction", "coordination",
            "solid_fraction_bulk", "roughness_d", "exposure_mean", "exposure_std")
SWEEP = "sweep.json"
SWEEP_CLAIMS = "sweep_claims.csv"  # beside sweep.json: claims.csv's columns and `engine`
SWEEP_CLAIMS_COLUMNS = ANALYSIS_TABLES["claims"][1] + ("engine",)
CROSSCHECK = "summary.json"
CROSSCHECK_KEYS = ("suites", "records", "cells", "gaps")
RECORD_KEYS = ("suite", "test", "case", "quantity", "code", "value", "reference", "error",
               "tolerance", "status", "explained_by")
CELL_KEYS = ("case", "code", "kn", "dt", "dt_crit", "dt_over_crit", "fraction", "predicted",
             "observed", "agreement", "reason")
COMPARISON = "comparison.json"  # `bedload compare --out DIR`
COMPARISON_KEYS = ("reference", "agree", "counts", "runs", "records")
COMPARISON_RECORD_KEYS = ("run", "code", "reference", "reference_code", "group", "quantity",
                          "verdict")
BENCH = "bench.json"
WORK_PRECISION = "work_precision.csv"
WORK_PRECISION_COLUMNS = ("case", "quantity", "code", "dt", "wall_s", "error", "tolerance",
                          "status")
EXTREMES = "extremes.csv"
EXTREMES_COLUMNS = ("case", "code", "kn", "dt", "dt_crit", "predicted", "observed", "agreement",
                    "reason")
MEASURED = "measured.csv"  # the measured stage: each flume run against its data
MEASURED_FIELDS = ("q_star_run", "q_star_run_err", "q_star_run_all", "q_star_run_all_err",
                   "q_star_data", "rms_phi", "rms_u_p_m_per_s", "channel_bottom_over_d")
MEASURED_COLUMNS = ("sweep", "data", "code", "coupling", "seed", "columns") + \
    MEASURED_FIELDS + ("moving_layer_run_d", "moving_layer_data_d", "bed_surface_run_d", "bed_surface_data_d")
MEASURED_PROFILES = "measured_profiles.csv"  # ... and their profiles on the data's grid
MEASURED_PROFILE_COLUMNS = ("sweep", "data", "code", "coupling", "seed", "z_over_d",
                            "phi_data", "u_p_data_m_per_s", "phi_run", "phi_run_err", "u_p_run_m_per_s",
                            "u_p_run_err_m_per_s")
THRESHOLD = "threshold.csv"  # the threshold stage: q* of each bed and tau*
THRESHOLD_COLUMNS = ("bed", "shields", "seeds", "q_star", "q_star_err")
THRESHOLDS = "thresholds.csv"  # ... and each bed's threshold (bedload.analysis.threshold)
THRESHOLDS_COLUMNS = ("bed", "tau_c", "err", "below", "above", "q_ref", "draws",
                      "undefined_draws", "d_star", "shields_curve")
CONVERGENCE = "convergence.csv"  # the convergence stage: q* of each case and setting
CONVERGENCE_COLUMNS = ("study", "case", "shields", "columns", "layers", "seeds", "q_star",
                       "q_star_err", "rel_err", "err_ok", "non_stationary_seeds",
                       "u_bottom_over_ustar", "u_bottom_over_ustar_err")
CAMPAIGN = "campaign.json"
DEFAULT_ANALYSIS = "analysis"  # RUN_DIR/analysis: where `bedload analyze` writes
CROSSCHECK_RUNS = "runs"  # a cross-check's run directories, beside its summary.json
MUTANTS = "mutants.json"  # `bedload crosscheck --mutants`: its folders are mutated runs
SCENES = "scenes"  # a campaign's resolved scenes, NAME.toml


@dataclass
class AnalysisFiles:
    """What `bedload analyze` wrote for one run."""

    dir: Path
    transport: dict | None = None
    profiles: pd.DataFrame | None = None
    modes: pd.DataFrame | None = None
    collisions: pd.DataFrame | None = None
    claims: pd.DataFrame | None = None
    bed: dict | None = None  # bed.json
    bed_profile: pd.DataFrame | None = None  # bed.csv

    @property
    def span(self) -> float:
        """s averaged (t_to - t_from of transport.json; 0 without one)."""
        t = self.transport
        return float(t["t_to"] - t["t_from"]) if t else 0.0


@dataclass
class RunFiles:
    """A run directory the report found: its meta and scene, and the analyses in it."""

    dir: Path
    meta: dict
    scene: Scene
    analysis: AnalysisFiles | None = None  # the run's analysis (see _link)
    windows: list = field(default_factory=list)  # its other analyses: other windows

    @property
    def analyses(self) -> list:
        return ([self.analysis] if self.analysis else []) + self.windows

    @property
    def code(self) -> str:
        return self.meta.get("engine", "?")

    def result(self):
        return open_result(self.dir)


@dataclass
class Crosscheck:
    """What `bedload crosscheck` wrote in one directory: summary.json, with its records
    and cells as tables."""

    dir: Path
    summary: dict
    records: pd.DataFrame
    cells: pd.DataFrame


@dataclass
class Comparison:
    """What `bedload compare` wrote in one directory: comparison.json."""

    dir: Path
    summary: dict

    @property
    def records(self) -> list:
        return self.summary["records"]


@dataclass
class Inputs:
    roots: list
    runs: list = field(default_factory=list)  # RunFiles
    crosschecks: list = field(default_factory=list)  # Crosscheck
    comparisons: list = field(default_factory=list)  # Comparison
    mutants: list = field(default_factory=list)  # (dir, mutants.json dict)
    sweeps: list = field(default_factory=list)  # (dir, sweep.json dict)
    sweep_claims: pd.DataFrame | None = None
    bench: list = field(default_factory=list)  # records of bedload bench --json
    work_precision: pd.DataFrame | None = None
    extremes: pd.DataFrame | None = None
    measured: pd.DataFrame | None = None  # the flume runs against their data
    measured_profiles: pd.DataFrame | None = None  # ... their profiles on its grid
    threshold: pd.DataFrame | None = None  # q* against tau* of each bed
    thresholds: pd.DataFrame | None = None  # each bed's threshold of motion
    convergence: pd.DataFrame | None = None  # q* against the numerical choices
    scenes: dict = field(default_factory=dict)  # name -> Scene, from campaigns' scenes/
    campaigns: list = field(default_factory=list)  # (dir, campaign.json dict)
    problems: list = field(default_factory=list)  # inputs that break the contract

    @property
    def empty(self) -> bool:
        return not (self.runs or self.crosschecks or self.comparisons or self.mutants
                    or self.bench
                    or self.campaigns
                    or self.sweeps or self.work_precision is not None
                    or self.extremes is not None or self.thresholds is not None
                    or self.measured is not None or self.convergence is not None)

    @property
    def cells(self) -> pd.DataFrame | None:
        """The stiffness and time-step cells of every cross-check (suite 5), or None."""
        tables = [c.cells for c in self.crosschecks if len(c.cells)]
        return pd.concat(tables, ignore_index=True) if tables else None


def collect(paths) -> Inputs:
    """Search every path (directory, or a bench JSON file) for report inputs."""
    roots = [Path(p) for p in paths]
    for root in roots:
        if not root.exists():
            raise ReportError(f"no such file or directory: {root}")
    found = Inputs(roots=roots)
    analyses = []
    for root in roots:
        if root.is_file():
            _read_file(root, found)
            continue
        for here, dirs, files in os.walk(root):
            here = Path(here)
            dirs[:] = sorted(d for d in dirs if not d.startswith(".")
                             and not ("meta.json" in files and d in STREAMS))
            if _read_dir(here, set(files), found, analyses):  # a cross-check's own runs
                dirs[:] = [d for d in dirs if d != CROSSCHECK_RUNS]
            if MUTANTS in files:  # the mutated cross-checks fail on purpose: not inputs
                record = _json(here / MUTANTS, found)
                if isinstance(record, dict) and isinstance(record.get("mutants"), list):
                    found.mutants.append((here, record))
                dirs[:] = []
    _link(analyses, found)
    found.runs.sort(key=lambda r: (r.scene.explicit, r.scene.fluid.shields, str(r.dir)))
    return found


def _read_file(path: Path, found: Inputs):
    if path.suffix == ".json":
        _read_bench(path, found)
    elif path.name == WORK_PRECISION:
        found.work_precision = _concat(found.work_precision,
                                       _csv(path, WORK_PRECISION_COLUMNS, found))
    else:
        found.problems.append(f"{path}: not a report input (docs/report.md lists them)")


def _read_dir(here: Path, files: set, found: Inputs, analyses: list) -> bool:
    """Read the inputs of one directory; whether it holds a cross-check's summary.json."""
    if "meta.json" in files and "scene.toml" in files:
        try:
            result = open_result(here)
            found.runs.append(RunFiles(here, result.meta, result.scene))
        except BedloadError as exc:
            found.problems.append(f"{here}: run directory unreadable: {exc}")
    if TRANSPORT in files or any(name in files for name, _ in ANALYSIS_TABLES.values()):
        analyses.append(_read_analysis(here, files, found))
    crosscheck = CROSSCHECK in files and _read_crosscheck(here, found)
    if COMPARISON in files:
        _read_comparison(here, found)
    if SWEEP in files:
        record = _json(here / SWEEP, found)
        if isinstance(record, dict):
            found.sweeps.append((here, record))
        if SWEEP_CLAIMS in files:
            found.sweep_claims = _concat(found.sweep_claims, _csv(
                here / SWEEP_CLAIMS, SWEEP_CLAIMS_COLUMNS, found))
    if BENCH in files:
        _read_bench(here / BENCH, found)
    if WORK_PRECISION in files:
        found.work_precision = _concat(found.work_precision,
                                       _csv(here / WORK_PRECISION, WORK_PRECISION_COLUMNS, found))
    if EXTREMES in files:
        found.extremes = _concat(found.extremes, _csv(here / EXTREMES, EXTREMES_COLUMNS, found))
    if MEASURED in files and MEASURED_PROFILES in files:
        found.measured = _concat(found.measured, _csv(here / MEASURED, MEASURED_COLUMNS, found))
        found.measured_profiles = _concat(found.measured_profiles, _csv(
            here / MEASURED_PROFILES, MEASURED_PROFILE_COLUMNS, found))
    if THRESHOLDS in files and THRESHOLD in files:
        found.threshold = _concat(found.threshold, _csv(here / THRESHOLD, THRESHOLD_COLUMNS,
                                                        found))
        found.thresholds = _concat(found.thresholds, _csv(here / THRESHOLDS,
                                                          THRESHOLDS_COLUMNS, found))
    if CONVERGENCE in files:
        found.convergence = _concat(found.convergence, _csv(here / CONVERGENCE,
                                                            CONVERGENCE_COLUMNS, found))
    if CAMPAIGN in files:
        record = _json(here / CAMPAIGN, found)
        if isinstance(record, dict):
            found.campaigns.append((here, record))
            for toml in sorted((here / SCENES).glob("*.toml")):
                try:
                    found.scenes[toml.stem] = load_scene(toml)
                except BedloadError as exc:
                    found.problems.append(f"{toml}: {exc}")
    return crosscheck


def _read_crosscheck(here: Path, found: Inputs) -> bool:
    """summary.json of `bedload crosscheck` (schema CROSSCHECK_SCHEMA); whether it is a
    cross-check's at all: a summary.json with no schema is someone else's (`bedload demo`
    writes one)."""
    path = here / CROSSCHECK
    summary = _json(path, found)
    if not isinstance(summary, dict) or "schema" not in summary:
        return False
    if summary["schema"] != CROSSCHECK_SCHEMA:
        found.problems.append(f"{path}: schema {summary['schema']}; this report reads "
                              f"{CROSSCHECK_SCHEMA}")
        return True
    if not _has(summary, CROSSCHECK_KEYS, path, found):
        return True
    tables = []
    for key, columns in (("records", RECORD_KEYS), ("cells", CELL_KEYS)):
        rows = summary[key]
        bad = sum(not isinstance(r, dict) or any(c not in r for c in columns) for r in rows)
        if bad:
            found.problems.append(f"{path}: {bad} of its {key} lack one of "
                                  f"{', '.join(columns)}")
            return True
        tables.append(pd.DataFrame(rows, columns=None if rows else list(columns)))
    records, cells = tables
    found.crosschecks.append(Crosscheck(here, summary, records, cells.assign(source=str(path))))
    return True


def _read_comparison(here: Path, found: Inputs):
    """comparison.json of `bedload compare` (schema COMPARE_SCHEMA). It is written last,
    so its presence says the directory's tables and figures are whole."""
    path = here / COMPARISON
    summary = _json(path, found)
    if not isinstance(summary, dict):
        return
    if summary.get("schema") != COMPARE_SCHEMA:
        found.problems.append(f"{path}: schema {summary.get('schema')}; this report reads "
                              f"{COMPARE_SCHEMA}")
        return
    if not _has(summary, COMPARISON_KEYS, path, found):
        return
    if not all(isinstance(summary[k], list) for k in ("runs", "records")):
        found.problems.append(f"{path}: its runs and records are not lists")
        return
    bad = sum(not isinstance(r, dict) or any(c not in r for c in COMPARISON_RECORD_KEYS)
              for r in summary["records"])
    if bad:
        found.problems.append(f"{path}: {bad} of its records lack one of "
                              f"{', '.join(COMPARISON_RECORD_KEYS)}")
        return
    found.comparisons.append(Comparison(here, summary))


def _read_analysis(here: Path, files: set, found: Inputs) -> AnalysisFiles:
    a = AnalysisFiles(here)
    if TRANSPORT in files:
        record = _json(here / TRANSPORT, found)
        if isinstance(record, dict) and _has(record, TRANSPORT_KEYS, here / TRANSPORT, found):
            a.transport = record
    for attr, (name, columns) in ANALYSIS_TABLES.items():
        if name in files:
            setattr(a, attr, _csv(here / name, columns, found))
    if BED in files:
        record = _json(here / BED, found)
        if isinstance(record, dict) and _has(record, BED_KEYS, here / BED, found):
            a.bed = record
    return a


def _link(analyses: list, found: Inputs):
    """Each analysis to its run: the run directory itself, its parent (RUN/analysis/), or
    the run named by transport.json's `run` (relative to the analysis directory). A run
    analysed more than once (over other windows) has as its analysis the one in its own
    directory or in RUN/analysis (where `bedload analyze` and the sweep write), else the
    one that averages longest; the others are its windows (which the work-precision
    section shows)."""
    by_dir = {r.dir.resolve(): r for r in found.runs}
    of_run = {}
    for a in analyses:
        named = (a.transport or {}).get("run")
        candidates = [a.dir, a.dir.parent] + ([a.dir / named] if named else [])
        run = next((by_dir[c.resolve()] for c in candidates if c.resolve() in by_dir), None)
        if run is None:
            found.problems.append(f"{a.dir}: analysis outputs without their run directory "
                                  f"(give the run directory too, or `run` in {TRANSPORT})")
        else:
            of_run.setdefault(id(run), (run, []))[1].append(a)
    for run, found_analyses in of_run.values():
        default = [a for a in found_analyses if a.dir in (run.dir, run.dir / DEFAULT_ANALYSIS)]
        run.analysis = (default or sorted(found_analyses, key=lambda a: -a.span))[0]
        run.windows = [a for a in found_analyses if a is not run.analysis]


def _read_bench(path: Path, found: Inputs):
    records = _json(path, found)
    if not isinstance(records, list) or not all(
            isinstance(r, dict) and set(BENCH_COLUMNS) <= set(r) for r in records):
        found.problems.append(f"{path}: not the output of `bedload bench --json` (a list of "
                              f"records with {', '.join(BENCH_COLUMNS)})")
        return
    found.bench += [dict(r, source=str(path)) for r in records]


def _json(path: Path, found: Inputs):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        found.problems.append(f"{path}: unreadable JSON: {exc}")
        return None


def _has(record: dict, keys, path: Path, found: Inputs) -> bool:
    lacking = [k for k in keys if k not in record]
    if lacking:
        found.problems.append(f"{path}: lacks {', '.join(lacking)}")
    return not lacking


def _csv(path: Path, columns, found: Inputs) -> pd.DataFrame | None:
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        found.problems.append(f"{path}: unreadable CSV: {exc}")
        return None
    lacking = [c for c in columns if c not in table.columns]
    if lacking:
        found.problems.append(f"{path}: lacks the columns {', '.join(lacking)}")
        return None
    return table.assign(source=str(path))


def _concat(old, new):
    if new is None:
        return old
    return new if old is None else pd.concat([old, new], ignore_index=True)
