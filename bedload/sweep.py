"""`bedload sweep`: the paper's five cases, several seeds each, in any engines, each run
analysed, and the tables across tau* (q* with its errors, layer thicknesses, profiles,
the paper's claims) aggregated over the seeds.

Runs go to local processes (`jobs`) or, with `scheduler`, to a Dask distributed cluster
(the optional extra `cluster`). A sweep run again on the same output directory
continues: finished runs and their analyses are kept, an interrupted native run resumes
from its checkpoint, any other unfinished run starts again. The layout of the output
directory, which the report reads, is in docs/analysis.md.
"""

from __future__ import annotations

import math
import signal
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import data
from .engines import NAMES, NATIVE
from .errors import BedloadError, InterruptedRun, SceneError
from .results import atomic_write, atomic_write_json
from .scene import Scene, load_scene

CASES = ("paper_tau0.05", "paper_tau0.25", "paper_tau0.50", "paper_tau1.50", "paper_tau3.00")
CONFIG = "sweep.json"


class SweepError(BedloadError):
    """A sweep cannot start or continue as asked."""


@dataclass(frozen=True)
class Task:
    """One run of a sweep: the resolved scene (as a dict: it travels to other processes)
    and where it goes."""

    engine: str
    case: str
    seed: int
    scene: dict
    run_dir: str
    t_from: float | None

    @property
    def key(self) -> str:
        return f"{self.engine}/{self.case}/seed{self.seed}"


def case_scene(case: str, engine: str, seed: int, duration=None, packing=None,
               settings: dict | None = None) -> Scene:
    """The scene of one run: the shipped case with the sweep's seed, duration, packing
    and settings, recording what the collision profile needs (the native model's own
    count where it has one, else the contacts at the saved frames)."""
    changes = {"run.seed": seed, **(settings or {})}
    if duration is not None:
        changes["time.duration"] = duration
    if packing is not None:
        changes["time.packing"] = packing
    scene = load_scene(data.scene_path(case)).replace(**changes)
    if engine == NATIVE:
        try:
            return scene.replace(**{"output.collisions": True})
        except SceneError:
            pass  # a model without the kernel's count: the contacts give a lower bound
    return scene.replace(**{"output.contacts": True})


def plan(out: Path, cases=CASES, seeds: int = 2, engines=(NATIVE,), duration=None,
         packing=None, settings: dict | None = None, t_from=None) -> list[Task]:
    for engine in engines:
        if engine not in NAMES:
            raise SweepError(f"unknown engine '{engine}' (choose from {', '.join(NAMES)})")
    if seeds < 1:
        raise SweepError(f"--seeds {seeds}: a sweep needs one seed at least")
    tasks = []
    for engine in engines:
        for case in cases:
            for seed in range(1, seeds + 1):
                scene = case_scene(case, engine, seed, duration, packing, settings)
                run_dir = out / "runs" / engine / case / f"seed{seed}"
                tasks.append(Task(engine, case, seed, scene.to_dict(), str(run_dir), t_from))
    return tasks


# -- one run, in a worker ---------------------------------------------------------------
def run_task(task: Task) -> dict:
    """Run (or keep, or resume) one run of the sweep and analyse it; returns its row of
    runs.csv. Errors of the run (a blow-up, an engine failure) are recorded, not raised."""
    from .engines import run
    from .results import open_result

    scene = Scene.from_dict(task.scene)
    run_dir = Path(task.run_dir)
    record = dict(engine=task.engine, case=task.case, shields=scene.fluid.shields,
                  seed=task.seed, run_dir=str(Path(*run_dir.parts[-4:])), error="")
    meta = _meta(run_dir)
    try:
        if meta.get("status") != "finished" and meta.get("status") != "blown-up":
            resume = (task.engine == NATIVE and (run_dir / "checkpoint.npz").is_file()
                      and meta.get("status") in ("running", "interrupted"))
            options = dict(resume=True) if resume else dict(overwrite=True)
            run(scene, engine=task.engine, out=run_dir, **options)
        meta = _meta(run_dir)
        if meta.get("status") == "finished":
            record.update(_analysis(open_result(run_dir), task))
    except BedloadError as exc:  # a blow-up, an engine's failure, an interruption
        record["error"] = str(exc)
    meta = _meta(run_dir)
    record.update(status=meta.get("status", "not run"), wall_time_s=meta.get("wall_time_s"),
                  resumed=meta.get("resumed", 0))
    return record


def _meta(run_dir: Path) -> dict:
    import json
    try:
        return json.loads((run_dir / "meta.json").read_text())
    except (FileNotFoundError, ValueError):
        return {}


def _analysis(result, task: Task) -> dict:
    """The run's analysis (kept where one of this very run and window exists)."""
    import json

    from .analysis import analyze, write
    from .analysis.window import SPIN_UP
    out = result.dir / "analysis"
    done = out / "analysis.json"
    if done.is_file():
        record = json.loads(done.read_text())
        meta = result.meta
        rule = "data" if task.t_from is None else "given"
        if (record.get("scene_hash"), record.get("run_wall_time_s"), record.get("t_from_asked"),
                record.get("window_rule")) == (meta.get("scene_hash"), meta.get("wall_time_s"),
                                               task.t_from, rule):
            return json.loads((out / "transport.json").read_text())
    analysis = analyze(result, t_from=SPIN_UP if task.t_from is None else task.t_from)
    write(analysis, out, figures=False, extra=dict(t_from_asked=task.t_from))
    return analysis.transport


# -- the sweep --------------------------------------------------------------------------
def sweep(out, cases=CASES, seeds: int = 2, engines=(NATIVE,), duration=None, packing=None,
          jobs: int = 1, scheduler: str | None = None, settings: dict | None = None,
          t_from=None, progress: bool = True) -> Path:
    """Run the sweep into `out` (continuing what is there) and aggregate it."""
    out = Path(out)
    if not isinstance(jobs, int) or jobs < 1:  # before anything is created
        raise SweepError(f"--jobs {jobs}: one job at least")
    tasks = plan(out, cases, seeds, engines, duration, packing, settings, t_from)
    _check_same_sweep(out, tasks)
    started = wallclock.perf_counter()
    config = dict(cases=list(cases), seeds=seeds, engines=list(engines), duration=duration,
                  packing=packing, settings=settings or {}, t_from=t_from, runs={})
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"cannot create the sweep's folder {out}: {exc.strerror}") from None
    records = {}
    bar = _bar(len(tasks), progress)
    try:
        with _TermAsInterrupt():
            for record in (_dask(tasks, scheduler) if scheduler else _local(tasks, jobs)):
                records[_key(record)] = record
                config["runs"][_key(record)] = {k: record[k] for k in ("status", "error")}
                atomic_write_json(out / CONFIG, config)
                if bar is not None:
                    bar.set_postfix_str(f"{_key(record)}: {record['status']}")
                    bar.update(1)
                if record["status"] == "interrupted":
                    raise KeyboardInterrupt
    except KeyboardInterrupt:
        raise InterruptedRun(f"sweep interrupted; run the same command again to continue "
                             f"(finished runs in {out} are kept)") from None
    finally:
        if bar is not None:
            bar.close()
    config["wall_time_s"] = wallclock.perf_counter() - started
    atomic_write_json(out / CONFIG, config)
    aggregate(out, [records[t.key] for t in tasks if t.key in records])
    return out


class _TermAsInterrupt:
    """SIGTERM (a batch scheduler's notice) stops the sweep as Ctrl-C does."""

    def __enter__(self):
        import threading
        self._previous = None
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGTERM, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGTERM, self._previous)
        return False


def _key(record) -> str:
    return f"{record['engine']}/{record['case']}/seed{record['seed']}"


def _check_same_sweep(out: Path, tasks):
    """A run directory made with another scene (other settings) is refused, never
    overwritten."""
    for task in tasks:
        meta = _meta(Path(task.run_dir))
        if meta and meta.get("scene_hash") != Scene.from_dict(task.scene).hash:
            raise SweepError(f"{task.run_dir} holds a run of another scene (other sweep "
                             f"settings); give this sweep another --out")


def _bar(total, wanted):
    if not wanted:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="run", desc="sweep", dynamic_ncols=True, disable=None)


def _local(tasks, jobs):
    """Runs in `jobs` local processes (spawned: no state of this process is shared). When
    the sweep stops early, the workers get SIGTERM: a native run writes its checkpoint."""
    if jobs < 1:
        raise SweepError(f"--jobs {jobs}: one job at least")
    if jobs == 1:
        yield from map(run_task, tasks)
        return
    import multiprocessing
    import os
    from concurrent.futures import ProcessPoolExecutor, as_completed
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_start, initargs=(os.getpid(),))
    futures = [pool.submit(_worker_task, t) for t in tasks]
    try:
        for future in as_completed(futures):
            yield future.result()
    except BaseException:
        for future in futures:
            future.cancel()
        for pid in list(pool._processes or {}):
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        raise
    finally:
        pool.shutdown(wait=True)


# -- a local worker's lifetime ----------------------------------------------------------
# A worker lives only as long as the sweep that started it: were the sweep killed (SIGKILL
# leaves it no time to stop them), its workers would go on holding their runs' locks.
ORPHAN_POLL = 0.2  # s between a worker's looks at its parent
_worker = dict(parent=None, busy=False)


def _orphaned() -> bool:
    import os
    return _worker["parent"] is not None and os.getppid() != _worker["parent"]


def _worker_start(parent: int):
    """A local worker's start. SIGTERM and SIGINT (the sweep stopping it, Ctrl-C in the
    terminal) end an idle worker at once and interrupt a busy one: an engine run ends
    its engine, a native run checkpoints (its own handler taking over while it runs).
    A thread watches the parent and, once it is gone, sends the worker SIGTERM."""
    import os
    import threading
    _worker["parent"] = parent
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, _worker_stop)
    if _orphaned():  # the parent died before this worker was up
        os._exit(130)

    def watch():
        while not _orphaned():
            wallclock.sleep(ORPHAN_POLL)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, daemon=True, name="bedload-parent-watch").start()


def _worker_stop(signum, frame):
    import os
    if not _worker["busy"]:
        os._exit(130)  # waiting for a task: nothing to save, no traceback to print
    raise KeyboardInterrupt


def _worker_task(task: Task) -> dict:
    import os
    _worker["busy"] = True
    try:
        return run_task(task)
    finally:
        _worker["busy"] = False
        if _orphaned():  # no one to report to: end here, not wait for the next task
            os._exit(130)


def _dask(tasks, address):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SweepError("--scheduler needs Dask distributed, the optional extra 'cluster': "
                         "pip install 'bedload[cluster]'") from None
    try:
        client = Client(address, timeout=30)
    except (OSError, TimeoutError) as exc:
        raise SweepError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        futures = client.map(run_task, tasks, pure=False)
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.close()


# -- aggregation over seeds -------------------------------------------------------------
ONE_SEED = "one seed: no error (the seed spread is unknown)"


def _mean_with_error(values, errors):
    """Mean over seeds, its error and the seeds' sd (bedload.analysis.stats.seed_mean:
    the larger of the runs' errors propagated and the seeds' spread over sqrt(n))."""
    from .analysis.stats import seed_mean
    return seed_mean(values, errors)


def aggregate(out, records: list[dict]):
    """Write the sweep's tables and figures from its runs' analyses (docs/analysis.md)."""
    from .analysis import claims, figures, formulas
    out = Path(out)
    runs = pd.DataFrame(records)
    _csv(out / "runs.csv", runs)
    if runs.empty or "q_star" not in runs:
        return
    done = runs[runs["status"] == "finished"].copy()
    done["analysis"] = [out / r / "analysis" for r in done["run_dir"]]
    groups = list(done.groupby(["engine", "case"], sort=False))
    transport_rows, layer_rows, measured = [], [], []
    profiles_of = {}
    for (engine, case), g in groups:
        tau = float(g["shields"].iloc[0])
        row = dict(engine=engine, case=case, shields=tau, seeds=len(g))
        for key in ("q_star", "q_star_crossings"):
            row[key], row[f"{key}_err"], row[f"{key}_seed_sd"] = _mean_with_error(
                g[key], g[f"{key}_err"])
            row[f"{key}_block_err"] = float(np.sqrt((g[f"{key}_err"] ** 2).sum()) / len(g))
        row.update(_stationarity(g))
        row.update({f"formula_{k}": v for k, v in formulas.evaluate(tau).iloc[0].items()})
        row["formula_median"] = formulas.median(tau)
        transport_rows.append(row)
        profiles_of[(engine, case)] = _seed_mean([pd.read_csv(a / "profiles.csv")
                                                  for a in g["analysis"]], ["y_over_d"])
        _csv(out / "profiles" / engine / f"{case}.csv", profiles_of[(engine, case)])
        layers = _seed_mean([pd.read_csv(a / "modes.csv") for a in g["analysis"]],
                            ["mode", "definition"],
                            value_columns={"thickness_over_d": "thickness_over_d_err"})
        layer_rows.append(layers.assign(engine=engine, case=case, shields=tau))
        tables = [pd.read_csv(a / "measurements.csv", keep_default_na=False,
                              na_values=["", "nan", "NaN"]) for a in g["analysis"]]
        m = _seed_mean(tables, ["quantity", "unit"], value_columns={"value": "err"})
        measured.append(m.assign(engine=engine, case=case, shields=tau,
                                 note=_notes(m["quantity"], tables, len(g))))
    transport = pd.DataFrame(transport_rows)
    _csv(out / "transport.csv", transport)
    layers = pd.concat(layer_rows, ignore_index=True)
    _csv(out / "layers.csv", layers)
    measurements = pd.concat(measured, ignore_index=True)
    _csv(out / "measurements.csv", measurements)
    judged = [claims.evaluate(m.assign(case=m["shields"])).assign(engine=engine)
              for engine, m in measurements.groupby("engine", sort=False)]
    _csv(out / "sweep_claims.csv", pd.concat(judged, ignore_index=True))
    _figures(out / "figures", transport, layers, profiles_of, figures)


def _stationarity(g: pd.DataFrame) -> dict:
    """The runs' stationarity tests (transport.json's `stationary`): how many passed, and
    the seeds whose window failed."""
    if "stationary" not in g:
        return dict(stationary_seeds=math.nan, non_stationary_seeds="")
    steady = g["stationary"].astype(str).str.lower() == "true"
    return dict(stationary_seeds=int(steady.sum()),
                non_stationary_seeds=" ".join(str(k) for k in g.loc[~steady, "seed"]),
                window_rule=str(g["window_rule"].iloc[0]) if "window_rule" in g else "")


def _notes(quantities, tables, seeds: int) -> list[str]:
    """What keeps each seed-mean quantity from deciding a claim: the runs' own notes
    (e.g. no contact starts between frames) and, with one seed, ONE_SEED."""
    own = {}
    for t in tables:
        if "note" in t:
            for q, note in zip(t["quantity"], t["note"].astype(object).fillna("").astype(str)):
                if note:
                    own.setdefault(q, set()).add(note)
    return ["; ".join(sorted(own.get(q, ())) + [ONE_SEED] * (seeds < 2)) for q in quantities]


def _seed_mean(tables: list[pd.DataFrame], keys, value_columns=None) -> pd.DataFrame:
    """Tables of the seeds of one case merged on `keys`: each value column (default:
    every Q with a Q_err) the mean over the seeds that have it with the error of
    `_mean_with_error`, other numeric columns their mean; `seeds` counts the tables."""
    first = tables[0]
    if value_columns is None:
        value_columns = {c: f"{c}_err" for c in first.columns if f"{c}_err" in first.columns}
    plain = [c for c in first.columns if c not in keys and c not in value_columns
             and c not in value_columns.values() and first[c].dtype.kind in "fi"]
    stacked = pd.concat([t.assign(_seed=k) for k, t in enumerate(tables)], ignore_index=True)
    if "y_over_d" in keys:
        stacked["y_over_d"] = stacked["y_over_d"].round(6)
    rows = []
    for key, g in stacked.groupby(keys, sort=True):
        row = dict(zip(keys, key if isinstance(key, tuple) else (key,)))
        for value, err in value_columns.items():
            row[value], row[err], _ = _mean_with_error(g[value], g[err])
        for c in plain:
            row[c] = float(g[c].mean())
        row["seeds"] = int(g["_seed"].nunique())
        rows.append(row)
    return pd.DataFrame(rows)


def _csv(path: Path, table: pd.DataFrame):
    path.parent.mkdir(parents=True, exist_ok=True)
    text = table.to_csv(index=False, float_format="%.10g").encode()
    atomic_write(path, lambda fh: fh.write(text))


def _figures(out: Path, transport, layers, profiles_of, figures):
    points = {engine: (g["shields"].to_numpy(), g["q_star"].to_numpy(),
                       g["q_star_err"].to_numpy())
              for engine, g in transport.groupby("engine", sort=False)}
    figures.transport_figure(points, out / "fig8_transport")
    for engine, g in layers.groupby("engine", sort=False):
        figures.layers_figure({tau: t for tau, t in g.groupby("shields")},
                              out / f"fig7_layers_{engine}")
        by_case = {f"tau* {t['shields'].iloc[0]:g}": profiles_of[(engine, case)]
                   for case, t in transport[transport["engine"] == engine].groupby(
                       "case", sort=False)}
        for name in ("fig5_number_density", "fig6_velocity", "fig9_drag_mean"):
            columns, xlabel, title = figures.PROFILES[name]
            figures.profile_figure(by_case, columns[:1], xlabel, f"{title} ({engine})",
                                   out / f"{name}_{engine}")


def main(args) -> int:
    """The CLI's `bedload sweep`."""
    settings = {}
    for item in args.set or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise SweepError(f"--set {item}: expected KEY=VALUE (e.g. fluid.origin_offset=0.5)")
        settings[key.strip()] = _toml_value(value.strip())
    cases = [c for item in args.cases or [] for c in item.split(",") if c] or CASES
    out = sweep(args.out, cases=cases, seeds=args.seeds,
                engines=args.engines.split(","), duration=args.duration,
                packing=args.packing, jobs=args.jobs, scheduler=args.scheduler,
                settings=settings, t_from=args.t_from)
    runs = pd.read_csv(out / "runs.csv")
    failed = runs[runs["status"] != "finished"]
    print(f"{len(runs) - len(failed)} of {len(runs)} runs finished -> {out}")
    for row in failed.itertuples():
        print(f"bedload: {row.engine}/{row.case}/seed{row.seed}: {row.status}: {row.error}")
    return 0 if failed.empty else 1


def _toml_value(text: str):
    import tomllib
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word: a string

