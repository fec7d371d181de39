"""What a suite works with: its runs (every code through the public `bedload.run`), the
tolerances, and the places its records, tables, figures and stability cells go."""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..engines import NAMES, NATIVE, equivalence, run
from ..engines.process import end_engines
from ..errors import BedloadError, BlowUpError, EngineError, UnstableError
from ..results import Result, open_result
from ..scene import Scene
from .evidence import allowed_failure, classify
from .mutants import mutate
from .tolerances import Tolerances, judge

# YADE and LIGGGHTS run as subprocesses: this many at a time beside the native runs,
# which step in this process
ENGINE_WORKERS = 2
STOP_POLL = 0.1  # s between the looks at the engines still running when a cross-check stops


@dataclass
class Job:
    name: str  # the scene's name within its suite
    scene: Scene
    code: str
    force: bool = False  # run past the stability limit (suite 5)
    timeout: float | None = None  # s, an engine's time limit (None: the engine's default)


@dataclass
class Outcome:
    """How one run ended: "finished", "blown-up" (BlowUpError), "failed" (EngineError:
    an engine crashed or its state went non-finite) or "refused" (UnstableError)."""

    name: str
    code: str
    scene: Scene
    status: str
    result: Result | None
    error: str
    wall_s: float
    run_dir: Path

    @property
    def finished(self) -> bool:
        return self.status == "finished"


def run_job(job: Job, run_dir: Path) -> Outcome:
    """Run one job into run_dir; how it ended, as an Outcome (never raised: the suites,
    and the campaign's extreme cases, classify a blow-up, they do not stop at it)."""
    start = time.perf_counter()
    status, result, error = "finished", None, ""
    try:
        limit = {} if job.code == NATIVE or job.timeout is None else dict(timeout=job.timeout)
        result = run(job.scene, engine=job.code, out=run_dir, force=job.force, overwrite=True,
                     **limit)
    except BlowUpError as exc:
        status, error = "blown-up", str(exc)
    except UnstableError as exc:
        status, error = "refused", str(exc)
    except EngineError as exc:
        status, error = "failed", str(exc)
    if result is None and (run_dir / "meta.json").is_file():
        result = open_result(run_dir)  # what a stopped run wrote before it stopped
    return Outcome(job.name, job.code, job.scene, status, result, error.splitlines()[0]
                   if error else "", time.perf_counter() - start, run_dir)


@dataclass
class Context:
    out: Path
    codes: tuple  # native first: the reference of every cross-code comparison
    quick: bool
    tolerances: Tolerances
    # the scene every suite builds its scenes from (bedload.crosscheck.setup); None: the
    # paper's setup, each suite's own scenes
    base: Scene | None = None
    setup: dict = field(default_factory=dict)  # summary.json's `setup`: whose it is
    skipped: dict = field(default_factory=dict)  # {suite: why the base makes it meaningless}
    suite: str = ""
    records: list = field(default_factory=list)
    cells: list = field(default_factory=list)
    gaps: list = field(default_factory=list)
    runs: list = field(default_factory=list)
    files: dict = field(default_factory=dict)
    mutant: object = None  # bedload.crosscheck.mutants.Mutant given to mutant_engine
    mutant_engine: str = ""
    mutated: int = 0  # runs given a wrong scene by the mutant
    _tables: dict = field(default_factory=dict)  # equivalence tables by (code, scene hash)

    @property
    def engines(self) -> tuple:
        return tuple(c for c in self.codes if c != NATIVE)

    @property
    def dir(self) -> Path:
        path = self.out / self.suite
        path.mkdir(parents=True, exist_ok=True)
        return path

    # -- runs ------------------------------------------------------------------------
    def run(self, jobs: list[Job]) -> dict:
        """Run the jobs (engines in parallel subprocesses, the native model here);
        returns {(name, code): Outcome}. A run that blows up, is refused or fails is an
        Outcome too: the suites classify, they do not crash."""
        root = self.out / "runs" / self.suite
        outcomes = {}
        given = {}  # the job each code runs: under a mutant, one engine's scene is wrong
        for j in jobs:
            scene, forced = mutate(self.mutant, self.mutant_engine, j.code, j.scene)
            self.mutated += scene is not j.scene
            given[j.name, j.code] = Job(j.name, scene, j.code, j.force or forced, j.timeout)
        with ThreadPoolExecutor(max_workers=ENGINE_WORKERS) as pool:
            pending = {key: pool.submit(run_job, job, root / job.name / job.code)
                       for key, job in given.items() if job.code != NATIVE}
            try:
                for key, job in given.items():
                    if job.code == NATIVE:
                        outcomes[key] = run_job(job, root / job.name / job.code)
                for key, future in pending.items():
                    outcomes[key] = future.result()
            except BaseException:  # Ctrl-C reaches this thread only: end the engines' runs
                pool.shutdown(wait=False, cancel_futures=True)
                while not all(f.done() for f in pending.values()):
                    end_engines()  # again for a run that started after the last call
                    time.sleep(STOP_POLL)
                raise
        for j in jobs:  # the suites judge against the scene they meant
            outcomes[j.name, j.code].scene = j.scene
        for o in outcomes.values():
            meta = o.result.meta if o.result is not None else {}
            self.runs.append(dict(suite=self.suite, scene=o.name, code=o.code,
                                  scene_hash=o.scene.hash, dt=o.scene.time.dt,
                                  n_particles=o.scene.n_particles, status=o.status,
                                  error=o.error, wall_s=o.wall_s,
                                  engine_version=meta.get("engine_version"),
                                  run_dir=str(o.run_dir.relative_to(self.out))))
        return outcomes

    def finished(self, outcomes: dict, name: str):
        """(code, Outcome) of each code's finished run of scene `name`. A run that did not
        finish fails its suite (a record with status "fail" naming how it ended), unless
        the list of allowed failures (reference/crosscheck_allowed_failures.toml) names
        its suite, scene and code with the reason, which the record then carries."""
        for code in self.codes:
            o = outcomes.get((name, code))
            if o is None:
                continue
            if o.finished:
                yield code, o
            else:
                self.failed_run(o)

    def failed_run(self, o: "Outcome"):
        """Record a run that did not finish as the evidence says it ended."""
        kind, evidence = classify(o)
        allowed = allowed_failure(self.suite, o.name, o.code)
        self.records.append(dict(
            suite=self.suite, test=o.name, case="run", quantity="the run finished",
            code=o.code, value=None, reference=None, reference_kind="run", unit="",
            law="scene", dt=o.scene.time.dt, scene_hash=o.scene.hash,
            note=f"{kind}: {evidence}" + (f"; allowed: {allowed}" if allowed else ""),
            error=None, tolerance=None, tolerance_name=None, error_kind=None,
            status="info" if allowed else "fail", explained_by=[], rows_detail=[],
            dt_error=None, outcome=kind))

    def jobs(self, name: str, scene: Scene, codes=None, force: bool = False,
             timeout: float | None = None) -> list[Job]:
        return [Job(name, scene, code, force, timeout) for code in (codes or self.codes)]

    # -- records ---------------------------------------------------------------------
    def equivalence(self, code: str, scene: Scene) -> dict | None:
        """The engine's equivalence table resolved for the scene; None for the model."""
        if code == NATIVE:
            return None
        key = (code, scene.hash)
        if key not in self._tables:
            self._tables[key] = equivalence(code, scene)
        return self._tables[key]

    def compare(self, tolerance: str, *, test: str, case: str, quantity: str, code: str,
                scene: Scene, value: float, reference: float, reference_kind: str = "exact",
                norm: float | None = None, scale: float | None = None,
                dt_error: float | None = None, unit: str = "", note: str = "",
                law: str = "scene", case_bounds: dict | None = None, **extra):
        """Judge `value` of `code` against `reference` with the named tolerance and keep
        the record. law: "scene" (the reference is the scene's law: rows of the
        equivalence table add their bounds to the tolerance) or "own" (the exact result of
        the law the code integrates). case_bounds: {row: bound} for the rows whose bound
        the case computes (bedload.crosscheck.tolerances)."""
        tol = self.tolerances[tolerance]
        verdict = judge(tol, float(value), float(reference), self.equivalence(code, scene),
                        norm=norm, scale=scale, dt_error=dt_error, own_law=law == "own",
                        case_bounds=case_bounds)
        notes = "; ".join(n for n in (note, verdict.pop("judge_note")) if n)
        record = dict(suite=self.suite, test=test, case=case, quantity=quantity, code=code,
                      value=float(value), reference=float(reference),
                      reference_kind=reference_kind, unit=unit or tol.unit, law=law,
                      dt=scene.time.dt, scene_hash=scene.hash, note=notes, **verdict, **extra)
        self.records.append(record)
        return record

    def report(self, *, test: str, case: str, quantity: str, code: str, scene: Scene,
               value: float, reference: float | None = None, reference_kind: str = NATIVE,
               unit: str = "", note: str = "", **extra):
        """A measured value shown beside the comparisons (status "info"): no verdict, and
        counted apart from them."""
        record = dict(suite=self.suite, test=test, case=case, quantity=quantity, code=code,
                      value=float(value),
                      reference=None if reference is None else float(reference),
                      reference_kind=reference_kind, unit=unit, law="scene", dt=scene.time.dt,
                      scene_hash=scene.hash, note=note, error=None, tolerance=None,
                      tolerance_name=None, error_kind=None, status="info",
                      explained_by=[], rows_detail=[], dt_error=None, **extra)
        self.records.append(record)
        return record

    def cell(self, **fields):
        """One cell of the stiffness and time-step map (suite 5)."""
        self.cells.append(dict(suite=self.suite, **fields))

    def gap(self, test: str, what: str, why: str):
        """A comparison the suite would make that cannot be made, and why."""
        self.gaps.append(dict(suite=self.suite, test=test, what=what, why=why))

    # -- files -----------------------------------------------------------------------
    def table(self, name: str, frame: pd.DataFrame) -> Path:
        path = self.dir / f"{name}.csv"
        frame.to_csv(path, index=False)
        self.files.setdefault(self.suite, []).append(str(path.relative_to(self.out)))
        return path

    def figure(self, fig, name: str) -> list[Path]:
        """Save a matplotlib figure as PNG and SVG in the suite's folder."""
        import matplotlib

        from ..analysis.figures import DPI, SVG
        paths = []
        with matplotlib.rc_context(SVG):
            for ext in ("png", "svg"):
                path = self.dir / f"{name}.{ext}"
                fig.savefig(path, dpi=DPI)
                paths.append(path)
                self.files.setdefault(self.suite, []).append(str(path.relative_to(self.out)))
        return paths


def require_native(codes) -> tuple:
    """The codes to run, native first (it is the reference and settles suite 3's
    packing); an unknown name is a BedloadError."""
    codes = [c.strip() for c in codes if c.strip()]
    for c in codes:
        if c not in NAMES:
            raise BedloadError(f"unknown code '{c}' (choose from {', '.join(NAMES)})")
    return (NATIVE,) + tuple(dict.fromkeys(c for c in codes if c != NATIVE))
