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

import time as wallclock
from pathlib import Path

import pandas as pd

from ..engines import NATIVE
from ..errors import InterruptedRun
from ..interrupts import TermAsInterrupt
from ..results import atomic_write_json
from .aggregate import ONE_SEED, aggregate
from .execute import dask, local
from .tasks import CASES, SweepError, Task, check_same_sweep, tasks

__all__ = ["CASES", "ONE_SEED", "SweepError", "Task", "aggregate", "main", "sweep", "tasks"]
CONFIG = "sweep.json"


def sweep(out, cases=CASES, seeds: int = 2, engines=(NATIVE,), duration=None, packing=None,
          jobs: int = 1, scheduler: str | None = None, settings: dict | None = None,
          t_from=None, progress: bool = True) -> Path:
    """Run the sweep into `out` (continuing what is there) and aggregate it."""
    out = Path(out)
    if not isinstance(jobs, int) or jobs < 1:  # before anything is created
        raise SweepError(f"--jobs {jobs}: one job at least")
    todo = tasks(out, cases, seeds, engines, duration, packing, settings, t_from)
    check_same_sweep(out, todo)
    started = wallclock.perf_counter()
    config = dict(cases=list(cases), seeds=seeds, engines=list(engines), duration=duration,
                  packing=packing, settings=settings or {}, t_from=t_from, runs={})
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"cannot create the sweep's folder {out}: {exc.strerror}") from None
    records = {}
    bar = _bar(len(todo), progress)
    try:
        with TermAsInterrupt():
            for record in (dask(todo, scheduler) if scheduler else local(todo, jobs)):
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
    aggregate(out, [records[t.key] for t in todo if t.key in records])
    return out


def _key(record) -> str:
    return f"{record['engine']}/{record['case']}/seed{record['seed']}"


def _bar(total, wanted):
    if not wanted:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="run", desc="sweep", dynamic_ncols=True, disable=None)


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

