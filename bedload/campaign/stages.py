"""`bedload validate`: the validation campaign of validation/campaign.toml, stage by
stage, then the report of everything it wrote.

The stages are the campaign's own (stability, work-precision, and the analysis windows
of the sweep's runs) and other `bedload` subcommands (sweep, the sensitivity stage's
sweeps, crosscheck, bench), which run as child processes through the CLI as a user would type
them. Every stage's wall time, status and command go into campaign.json beside the
outputs, rewritten after each stage, so a campaign stopped half-way reports what it
finished.

    OUT/campaign.json      stages, machine, commit, the campaign file's path
    OUT/scenes/NAME.toml   the campaign's scenes, resolved (the report checks each)
    OUT/extremes.csv       the extreme cases run past the check (their runs are not kept;
                           an engine's log that a reason names is, under OUT/logs/)
    OUT/work_precision/    work_precision.csv
    OUT/sensitivity/NAME/  each variant's `bedload sweep` of the paper's cases ("paper":
                           the cases themselves)
    OUT/threshold/         the threshold stage: BED/tauT/ its sweeps, threshold.csv q*
                           against tau* of each bed, thresholds.csv each bed's threshold
    OUT/convergence/       the convergence stage: width-N/, layers-xF/CASE/ its sweeps,
                           convergence.csv q* of each case and setting
    OUT/sweep/NAME/        each `bedload sweep` of the campaign; the first seed's runs
                           analysed again over shorter windows (RUN/window-Ts/)
    OUT/crosscheck/, OUT/bench.json   what those commands wrote
    OUT/logs/STAGE.log     each child process's output
    OUT/report.html
"""

from __future__ import annotations

import copy
import datetime
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from importlib.resources import files
from pathlib import Path

import pandas as pd

from .. import data
from ..analysis import analyze, write
from ..analysis.threshold import Q_REF, d_star, shields_curve, threshold
from ..crosscheck.context import Job, run_job
from ..crosscheck.stiffness import agreement, observe, time_limit
from ..engines import NATIVE
from ..errors import BedloadError, ReportError, SceneError
from ..report.build import build_report
from ..report.inputs import (CAMPAIGN, CONVERGENCE, CONVERGENCE_COLUMNS, EXTREMES,
                             EXTREMES_COLUMNS, MEASURED, MEASURED_COLUMNS,
                             MEASURED_FIELDS, MEASURED_PROFILES, SCENES, THRESHOLD,
                             THRESHOLD_COLUMNS, THRESHOLDS, THRESHOLDS_COLUMNS)
from ..report.provenance import machine, source
from ..report.sections import crosscode, number
from ..results import atomic_write, atomic_write_json, open_result
from ..scene import Scene, load_scene
from ..stability import verdict
from . import work_precision as wp

CAMPAIGN_FILE = files("bedload") / "validation" / "campaign.toml"
STAGES = ("stability", "work-precision", "bench", "sweep", "sensitivity", "threshold",
          "convergence", "measured", "crosscheck", "mutants")


def load_campaign(path=None, quick: bool = False) -> dict:
    """The campaign file (the shipped validation/campaign.toml unless `path`), with its
    [quick] tables laid over the others where `quick`."""
    source_path = Path(path) if path else CAMPAIGN_FILE
    try:
        config = tomllib.loads(source_path.read_text())
    except FileNotFoundError:
        raise ReportError(f"campaign file not found: {source_path}") from None
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ReportError(f"campaign file {source_path}: {exc}") from None
    overlay = config.pop("quick", {})
    if quick:
        config = _merge(config, overlay)
    config["path"] = str(source_path)
    stages = _get(config, "campaign.stages")
    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        raise ReportError(f"campaign file {source_path}: unknown stage {', '.join(unknown)} "
                          f"(stages: {', '.join(STAGES)})")
    if "sweep" in stages:
        _check_sweeps(config)
    return config


SWEEP_KEYS = ("name", "cases", "seeds", "duration")


def _check_sweeps(config: dict):
    """[[sweep]]: one table per `bedload sweep`, each with SWEEP_KEYS, names apart."""
    sweeps = _get(config, "sweep")
    where = f"campaign file {config['path']}"
    if not isinstance(sweeps, list) or not all(isinstance(t, dict) for t in sweeps):
        raise ReportError(f"{where}: the sweeps are [[sweep]] tables, one per bedload sweep")
    for t in sweeps:
        lacking = [k for k in SWEEP_KEYS if k not in t]
        if lacking:
            raise ReportError(f"{where}: a [[sweep]] lacks {', '.join(lacking)}")
    names = [t["name"] for t in sweeps]
    if len(set(names)) < len(names):
        raise ReportError(f"{where}: two [[sweep]] tables share a name ({', '.join(names)})")


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and \
            isinstance(out.get(key), dict) else value
    return out


def _get(config: dict, dotted: str):
    node = config
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ReportError(f"campaign file {config.get('path')}: no key '{dotted}'")
        node = node[part]
    return node


def bedload_command(args: list, log: Path, stdout: Path | None = None) -> int:
    """Run `bedload ARGS` as a child process; its exit code. Its output goes to `log`,
    or, where `stdout` is given, its standard output there and its errors to `log`;
    `stdout` is replaced only once the command has succeeded (a failed or interrupted
    command leaves the earlier file as it was)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    argv = [sys.executable, "-m", "bedload.cli", *[str(a) for a in args]]
    with open(log, "w") as err:
        if stdout is None:
            return subprocess.run(argv, stdout=err, stderr=subprocess.STDOUT,
                                  stdin=subprocess.DEVNULL).returncode
        part = stdout.with_name(stdout.name + ".part")
        with open(part, "w") as out:
            code = subprocess.run(argv, stdout=out, stderr=err,
                                  stdin=subprocess.DEVNULL).returncode
        if code == 0:
            part.replace(stdout)
        else:
            part.unlink()
        return code


def _failed(code: int, log: Path) -> str:
    """A failed command in words: its exit code and the last line it wrote."""
    try:
        lines = [line for line in log.read_text().splitlines() if line.strip()]
    except OSError:
        lines = []
    return f"exit code {code}" + (f": {lines[-1].strip()}" if lines else "") + f"; log {log}"


def _command_line(args) -> str:
    return "bedload " + " ".join(str(a) for a in args)


# -- the stages -------------------------------------------------------------------------
def stage_stability(config, out: Path, progress):
    """The campaign's scenes written out (the report checks each), and the extreme cases
    run forced on the paper's bed: what each code did, classified and held against the
    check as the cross-check's suite 5 does (bedload.crosscheck.stiffness)."""
    names = config.get("stability", {}).get("scenes") or data.scene_names()
    (out / SCENES).mkdir(parents=True, exist_ok=True)
    for name in names:
        load_scene(data.scene_path(name)).save(out / SCENES / f"{name}.toml")
    rows = []
    with tempfile.TemporaryDirectory(prefix="bedload-extremes-") as tmp:
        for case in config.get("stability", {}).get("extreme", []):
            # contacts recorded: an overlap deeper than the energy bound is an inaccuracy
            scene = load_scene(data.scene_path(case["scene"])).replace(
                **{**case.get("set", {}), "output.contacts": True})
            scene.save(out / SCENES / f"{_slug(case['name'])}.toml")
            ok, worst = verdict(scene)
            for code in case.get("codes", config["campaign"]["codes"]):
                progress(f"stability: {case['name']} in {code}")
                slug = _slug(case["name"])
                observed, reason = _forced(scene, code, Path(tmp) / slug / code,
                                           out / "logs" / f"stability-{slug}-{code}.log")
                rows.append(dict(case=case["name"], code=code, kn=scene.contact.kn,
                                 dt=scene.time.dt, dt_crit=float(worst["dt_crit"]),
                                 predicted="stable" if ok else "unstable", observed=observed,
                                 agreement=agreement(ok, observed), reason=reason))
    table = pd.DataFrame(rows, columns=list(EXTREMES_COLUMNS)).to_csv(index=False).encode()
    atomic_write(out / EXTREMES, lambda fh: fh.write(table))
    return "done", "", f"{len(names)} scenes, {len(rows)} extreme runs"


def _forced(scene: Scene, code: str, target: Path, log: Path):
    """Run past the check: (observed, reason), observed "stable", "inaccurate",
    "blew-up", "timed-out", "failed" (bedload.crosscheck.stiffness.observe, from the
    run's evidence) or "not-run" (the engine is not installed here). An engine run the check calls unstable gets the suite's time limit:
    a diverged state can slow an engine down without stopping it. The run goes into
    `target`, which is not kept; the engine's log, where it has one, is kept as `log` and
    the reason names that."""
    why = wp.unavailable(code)
    if why:
        return "not-run", why
    outcome = run_job(Job(code, scene, code, force=True, timeout=time_limit(scene)), target)
    sheared = scene.fluid_on and scene.fluid.shields > 0
    observed, reason, _ = observe(outcome, settles=not sheared)
    engine_log = target / f"{code}.log"
    if engine_log.exists():
        log.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(engine_log, log)
        reason = reason.replace(str(engine_log), str(log))
        if reason and str(log) not in reason:
            reason += f" (log: {log})"
    return observed, reason or f"finished in {outcome.wall_s:.3g} s"


def _slug(name: str) -> str:
    """A case's name as a file name: "kn = 100 x Table 1" -> "kn-100-x-table-1"."""
    words = "".join(c if c.isalnum() or c in ".*+-" else " " for c in name.lower()).split()
    return "-".join(words).replace("*", "")


def stage_work_precision(config, out: Path, progress):
    table = config["work_precision"]
    cases = {name: [float(dt) for dt in dts] for name, dts in table["dt"].items()}
    unknown = sorted(set(cases) - set(wp.CASES))
    if unknown:
        raise ReportError(f"campaign file {config['path']}: unknown work-precision case "
                          f"{', '.join(unknown)} (cases: {', '.join(wp.CASES)})")
    path = out / "work_precision"
    for name, dts in cases.items():
        if not dts:  # a [quick] table leaves a case out with an empty list
            continue
        codes = table.get("codes_of", {}).get(name, table.get("codes",
                                                              config["campaign"]["codes"]))
        wp.work_precision(path / name, {name: dts}, codes, copies=table.get("copies", wp.COPIES),
                          progress=progress)
    return "done", "", f"{len(cases)} cases"


def stage_bench(config, out: Path, progress):
    table = config.get("bench", {})
    args = ["bench", "--json"] + (["--quick"] if table.get("quick") else []) + \
        (["--engines"] if table.get("engines") else []) + \
        (["--rounds", table["rounds"]] if "rounds" in table else []) + \
        [a for case in table.get("cases", []) for a in ("--case", case)]
    progress(_command_line(args))
    log = out / "logs" / "bench.log"
    code = bedload_command(args, log, stdout=out / "bench.json")
    if code != 0:
        return "failed", _failed(code, log), _command_line(args)
    return "done", "", _command_line(args)


def stage_sweep(config, out: Path, progress):
    """Each [[sweep]] of the campaign, `bedload sweep` into OUT/sweep/NAME; then the
    first seed's runs analysed again over the last `windows` seconds of each (the
    standard error against the averaged duration, in the report's work-precision
    section)."""
    return _sweeps(config["sweep"], out, "sweep", config, progress, windows=True)


def _sweeps(tables, out: Path, folder: str, config, progress, windows=False):
    """Each table a `bedload sweep` into OUT/folder/NAME (with, where `windows`, the
    table's analysis windows); the stage's (status, note, commands)."""
    statuses, notes, commands = [], [], []
    for t in tables:
        target = out / folder / t["name"]
        args = ["sweep", "--cases", ",".join(t["cases"]), "--seeds", t["seeds"],
                "--engines", ",".join(t.get("engines", config["campaign"]["codes"])),
                "--duration", t["duration"], "--jobs", t.get("jobs", 2), "--out", target] + \
            [a for key, value in t.get("set", {}).items() for a in ("--set", f"{key}={value}")]
        if "packing" in t:
            args += ["--packing", t["packing"]]
        progress(_command_line(args))
        commands.append(_command_line(args))
        log = out / "logs" / f"{folder}-{t['name']}.log"
        code = bedload_command(args, log)
        # 1: some runs did not finish (runs.csv says which); the others are analysed
        status = {0: "done", 1: "partial"}.get(code, "failed")
        statuses.append(status)
        if status != "done":
            notes.append(f"{t['name']}: {_failed(code, log)}")
        if status != "failed" and windows:
            _windows(target, t.get("windows", []), progress)
    status = "done" if all(s == "done" for s in statuses) else \
        "failed" if all(s == "failed" for s in statuses) else "partial"
    return status, "; ".join(notes), " && ".join(commands)


def window_dir(seconds: float) -> str:
    return f"window-{seconds:g}s"


def _windows(sweep_dir: Path, windows, progress):
    """The finished runs of seed 1 analysed over their last `windows` seconds (tables
    only), beside the sweep's own analysis: RUN/window-Ts/. A window as long as the
    sweep's own, or longer, is left out."""
    try:
        runs = pd.read_csv(sweep_dir / "runs.csv")
    except (OSError, ValueError):
        return
    for row in runs[(runs["status"] == "finished") & (runs["seed"] == 1)].itertuples():
        run_dir = sweep_dir / row.run_dir
        result = None
        for seconds in windows:
            if seconds >= row.t_to - row.t_from:
                continue
            progress(f"sweep: {row.run_dir} analysed over its last {seconds:g} s")
            result = result or open_result(run_dir)
            write(analyze(result, t_from=row.t_to - seconds), run_dir / window_dir(seconds),
                  figures=False)


def stage_crosscheck(config, out: Path, progress):
    """`bedload crosscheck` of the campaign's suites or scenes. Exit code 1 is a
    comparison that failed: the stage is done, the report shows which."""
    t = config["crosscheck"]
    args = ["crosscheck", *t.get("targets", []), "--engines",
            ",".join(t.get("engines", config["campaign"]["codes"]))] + \
        (["--quick"] if t.get("quick") else []) + ["--out", out / "crosscheck"]
    return _judging_stage(args, out, "crosscheck", "summary.json",
                          f"some comparisons fail (section {number(crosscode.ANCHOR)})", progress)


def stage_mutants(config, out: Path, progress):
    """`bedload crosscheck --mutants`: the quick suites with each wrong engine input.
    Exit code 1 is a mutant that survived: the stage is done, the report shows which."""
    t = config.get("mutants", {})
    args = ["crosscheck", "--mutants", *t.get("names", []), "--engines",
            ",".join(t.get("engines", [c for c in config["campaign"]["codes"]
                                       if c != NATIVE])), "--out", out / "mutants"]
    return _judging_stage(args, out, "mutants", "mutants.json",
                          f"a mutant survived (section {number(crosscode.ANCHOR)})", progress)


def _judging_stage(args, out: Path, name: str, written: str, judged: str, progress):
    """Run a command whose exit code 1 is a verdict it wrote into out/name/written (the
    stage is done, with `judged` as its note), any other non-zero code a failure."""
    progress(_command_line(args))
    log = out / "logs" / f"{name}.log"
    code = bedload_command(args, log)
    if code == 1 and (out / name / written).is_file():
        return "done", judged, _command_line(args)
    return ("done", "", _command_line(args)) if code == 0 else \
        ("failed", _failed(code, log), _command_line(args))


def stage_sensitivity(config, out: Path, progress):
    """The paper's cases and their variants (scene keys changed), each a native `bedload
    sweep` of the same cases, seeds and duration into OUT/sensitivity/NAME: the report
    sets each variant's q* against the paper's case run alike (the transport section)."""
    t = config["sensitivity"]
    common = {k: t[k] for k in ("cases", "seeds", "duration", "jobs", "packing") if k in t}
    tables = [dict(common, name=_slug(v["name"]), engines=[NATIVE], set=v["set"])
              for v in [{"name": "paper", "set": {}}] + t.get("variant", [])]
    return _sweeps(tables, out, "sensitivity", config, progress)


def stage_threshold(config, out: Path, progress):
    """The threshold of motion on each bed of [[threshold.bed]]: a native `bedload sweep`
    of the case at each tau* of `shields` into OUT/threshold/BED/tauT, then q* against
    tau* (OUT/threshold/threshold.csv) and each bed's threshold with its error
    (OUT/threshold/thresholds.csv: bedload.analysis.threshold, beside the Shields curve
    at the grains' D*)."""
    t = config["threshold"]
    common = {k: t[k] for k in ("seeds", "duration", "jobs", "packing") if k in t}
    beds = t.get("bed", [{"name": "lattice", "set": {}}])
    tables = [dict(common, name=f"{_slug(b['name'])}/tau{tau:.3f}", cases=[t["case"]],
                   engines=[NATIVE], set={**b.get("set", {}), "fluid.shields": tau})
              for b in beds for tau in t["shields"]]
    status, note, commands = _sweeps(tables, out, "threshold", config, progress)
    (out / "threshold").mkdir(parents=True, exist_ok=True)
    rates, found = threshold_tables(out / "threshold", beds, t["shields"], t["case"],
                                    t.get("q_ref", Q_REF))
    for name, table in ((THRESHOLD, rates), (THRESHOLDS, found)):
        atomic_write(out / "threshold" / name,
                     lambda fh, t=table: fh.write(t.to_csv(index=False).encode()))
    return status, note, f"{len(tables)} sweeps: " + commands.split(" && ")[0] + " ..."


def threshold_tables(root: Path, beds, shields, case: str, q_ref: float):
    """(q* of each bed and tau*, each bed's threshold) from the sweeps under root."""
    rows = []
    for b in beds:
        for tau in shields:
            folder = root / _slug(b["name"]) / f"tau{tau:.3f}"
            try:
                q = pd.read_csv(folder / "transport.csv").iloc[0]
                runs = pd.read_csv(folder / "runs.csv")
            except (OSError, ValueError, IndexError):
                continue  # that sweep did not finish: the bed's curve lacks the point
            # the spin-up: flow start to half the stationary flux (the window rule's
            # t_half), meaningful only where the bed moves
            moving = float(q["q_star"]) > q_ref
            t_half = runs["t_half"].dropna() if moving and "t_half" in runs else pd.Series([])
            rows.append(dict(bed=b["name"], shields=float(tau), seeds=int(q["seeds"]),
                             q_star=float(q["q_star"]), q_star_err=float(q["q_star_err"]),
                             non_stationary_seeds=q.get("non_stationary_seeds", ""),
                             spin_up_s=t_half.mean() if len(t_half) else math.nan,
                             spin_up_sd=t_half.std(ddof=1) if len(t_half) > 1 else math.nan))
    rates = pd.DataFrame(rows, columns=list(THRESHOLD_COLUMNS) + [
        "non_stationary_seeds", "spin_up_s", "spin_up_sd"])
    scene = load_scene(data.scene_path(case))
    dstar = d_star(scene.particles.diameter, scene.specific_gravity, scene.run.gravity,
                   scene.fluid.viscosity)
    found = []
    for name, g in rates.groupby("bed", sort=False):
        found.append(dict(bed=name, **threshold(g["shields"], g["q_star"], g["q_star_err"],
                                                q_ref), d_star=dstar,
                          shields_curve=shields_curve(dstar)))
    return rates, pd.DataFrame(found, columns=list(THRESHOLDS_COLUMNS))


def stage_convergence(config, out: Path, progress):
    """q* against the numerical choices (bedload.analysis.convergence): a native `bedload
    sweep` of `cases` at each width of `columns` (the bed as deep: its layers kept) into
    OUT/convergence/width-N, and of `depth_cases` at their own width with their layers
    times each factor of `layers` into OUT/convergence/layers-xF/CASE (factor 1 only for a
    case the width study does not run at its own width: each scene and seed runs once);
    the seeds' q* of each into OUT/convergence/CONVERGENCE."""
    t = config["convergence"]
    common = {k: t[k] for k in ("seeds", "duration", "jobs", "packing") if k in t}
    tables = [dict(common, name=f"width-{n}", cases=t["cases"], engines=[NATIVE],
                   set={"bed.columns": n}) for n in t["columns"]]
    tables += [dict(common, name=f"layers-x{f:g}/{case}", cases=[case], engines=[NATIVE],
                    set={"bed.layers": _layers(case, f)})
               for f in t["layers"] for case in t.get("depth_cases", t["cases"])
               if f != 1 or not _in_width_study(case, t)]
    status, note, commands = _sweeps(tables, out, "convergence", config, progress)
    table = convergence_table(out / "convergence", tables,
                              t.get("depth_cases", t["cases"]))
    atomic_write(out / "convergence" / CONVERGENCE,
                 lambda fh: fh.write(table.to_csv(index=False).encode()))
    return status, note, f"{len(tables)} sweeps: " + commands.split(" && ")[0] + " ..."


def _in_width_study(case: str, t: dict) -> bool:
    """The width study runs `case` at its own width (its bed as the depth study's x1)."""
    return case in t["cases"] and load_scene(data.scene_path(case)).bed.columns in t["columns"]


def _layers(case: str, factor: float) -> int:
    """The layers of `case`'s bed times `factor`, rounded."""
    return int(round(load_scene(data.scene_path(case)).bed.layers * factor))


def convergence_table(root: Path, tables, depth_cases) -> pd.DataFrame:
    """A row per case and study of each finished sweep under root (CONVERGENCE_COLUMNS):
    its settings, the seeds' q* with its error, and the lowest loose layer's speed from
    the sweep's seed-mean profile. A width sweep's run of a case of `depth_cases` at its
    own width is the depth study's x1 as well."""
    from ..analysis.convergence import TARGET, bottom_speed
    rows = []
    for t in tables:
        folder = root / t["name"]
        try:
            transport = pd.read_csv(folder / "transport.csv", keep_default_na=False,
                                    na_values=["", "nan", "NaN"])
        except (OSError, ValueError):
            continue  # that sweep did not finish: the study lacks its point
        for r in transport.itertuples():
            own = load_scene(data.scene_path(r.case))
            scene = own.replace(**t["set"])
            studies = ["depth"]
            if t["name"].startswith("width-"):
                studies = ["width"] + (["depth"] if r.case in depth_cases
                                       and scene.bed.columns == own.bed.columns else [])
            try:
                u, u_err = bottom_speed(pd.read_csv(folder / "profiles" / r.engine /
                                                    f"{r.case}.csv"))
            except (OSError, ValueError, KeyError):
                u, u_err = math.nan, math.nan
            rel = r.q_star_err / abs(r.q_star) if r.q_star else math.nan
            stopped = getattr(r, "non_stationary_seeds", "")
            rows += [dict(study=study, case=r.case, shields=r.shields,
                          columns=scene.bed.columns, layers=scene.bed.layers, seeds=r.seeds,
                          q_star=r.q_star, q_star_err=r.q_star_err, rel_err=rel,
                          err_ok=bool(rel < TARGET),
                          non_stationary_seeds="" if pd.isna(stopped) else str(stopped),
                          u_bottom_over_ustar=u, u_bottom_over_ustar_err=u_err)
                     for study in studies]
    return pd.DataFrame(rows, columns=list(CONVERGENCE_COLUMNS))


def stage_measured(config, out: Path, progress):
    """Frey's (2014) flume runs (bedload.frey2014) against their measured profiles: the
    periodic length study (the first run at each of `lengths` columns, its bed as thick),
    then each run of `runs` as shipped, in each code of `engines`, and, where `one_way`,
    each natively with the one-way log law in place of the column (frey2014.ONE_WAY_KEYS)
    named RUN-one-way; every finished run
    compared with its data (bedload.analysis.measured) into OUT/measured/MEASURED, one row
    a run, and its profiles into OUT/measured/MEASURED_PROFILES."""
    from .. import frey2014
    t = config["measured"]
    common = {k: t[k] for k in ("seeds", "duration", "jobs") if k in t}
    first = t["runs"][0]
    thickness = frey2014.RUNS[first][1]
    tables = [dict(common, name=f"length-{n}", cases=[first], engines=[NATIVE],
                   set=frey2014.length_keys(thickness, n)) for n in t.get("lengths", [])]
    tables += [dict(common, name=run, cases=[run], engines=t.get("engines", [NATIVE]))
               for run in t["runs"]]
    if t.get("one_way"):
        tables += [dict(common, name=f"{run}-one-way", cases=[run], engines=[NATIVE],
                        set=frey2014.ONE_WAY_KEYS) for run in t["runs"]]
    status, note, commands = _sweeps(tables, out, "measured", config, progress)
    rows, profiles = measured_tables(out / "measured", tables, progress)
    for name, table in ((MEASURED, rows), (MEASURED_PROFILES, profiles)):
        atomic_write(out / "measured" / name,
                     lambda fh, t=table: fh.write(t.to_csv(index=False).encode()))
    return status, note, f"{len(tables)} sweeps: " + commands.split(" && ")[0] + " ..."


def measured_tables(root: Path, tables, progress) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(a row per finished run of the sweeps under root against its run's data, their
    profiles): each run compared as `bedload compare-data RUN NAME` would, the
    comparison's files written into RUN/measured/NAME/."""
    from ..analysis import measured
    from ..data import measured_file
    rows, profiles = [], []
    for t in tables:
        data_name = t["cases"][0]
        data = measured.read_data(measured_file(data_name))
        try:
            runs = pd.read_csv(root / t["name"] / "runs.csv")
        except (OSError, ValueError):
            continue  # that sweep did not run: its rows are missing
        for row in runs[runs["status"] == "finished"].itertuples():
            run_dir = root / t["name"] / row.run_dir
            progress(f"measured: {row.run_dir} against {data_name}")
            result = open_result(run_dir)
            c = measured.compare(result, data)
            measured.write(c, run_dir / "measured" / data_name)
            r = c.record
            what = dict(sweep=t["name"], data=data_name, code=row.engine,
                        coupling=result.scene.fluid.coupling, seed=int(row.seed),
                        columns=int(result.scene.bed.columns))
            rows.append(dict(what, **{k: r[k] for k in MEASURED_FIELDS},
                             moving_layer_run_d=r["moving_layer_run"]["depth_over_d"],
                             moving_layer_data_d=r["moving_layer_data"]["depth_over_d"],
                             bed_surface_run_d=r["moving_layer_run"]["bed_surface_over_d"],
                             bed_surface_data_d=r["moving_layer_data"]["bed_surface_over_d"]))
            profiles.append(c.table.assign(**what))
    return (pd.DataFrame(rows, columns=list(MEASURED_COLUMNS)),
            pd.concat(profiles, ignore_index=True) if profiles else pd.DataFrame())


RUNNERS = {"stability": stage_stability, "work-precision": stage_work_precision,
           "bench": stage_bench, "sweep": stage_sweep, "sensitivity": stage_sensitivity,
           "threshold": stage_threshold, "convergence": stage_convergence,
           "measured": stage_measured,
           "crosscheck": stage_crosscheck,
           "mutants": stage_mutants}


def validate(out, campaign=None, quick: bool = False, only=None, progress=print) -> Path:
    """Run the campaign's stages (or those of `only`) into `out`, then build
    out/report.html from all that out holds; returns the report's path."""
    out = Path(out)
    config = load_campaign(campaign, quick)
    for name in only or ():
        if name not in STAGES:
            raise ReportError(f"--only {name}: no such stage (stages: {', '.join(STAGES)})")
    # a study too long for the default campaign is a stage it leaves out: --only runs it
    stages = [s for s in STAGES if s in only] if only else config["campaign"]["stages"]
    out.mkdir(parents=True, exist_ok=True)
    record = _previous(out)
    record.update(campaign=config["path"], quick=quick, machine=machine(), source=source(),
                  started=datetime.datetime.now().astimezone().isoformat(timespec="seconds"))
    for name in stages:
        started = time.perf_counter()
        try:
            status, reason, command = RUNNERS[name](config, out, progress)
        except (ReportError, SceneError):
            raise  # the campaign file is wrong: nothing later would be right either
        except BedloadError as exc:  # a run failed: the stage says so, the others go on
            status, reason, command = "failed", str(exc).splitlines()[0], ""
        entry = dict(name=name, status=status, reason=reason, command=command,
                     wall_s=time.perf_counter() - started)
        record["stages"] = [s for s in record["stages"] if s["name"] != name] + [entry]
        record["wall_s"] = sum(s["wall_s"] for s in record["stages"])
        atomic_write_json(out / CAMPAIGN, record)
        progress(f"{name}: {status} in {entry['wall_s']:.1f} s" + (f" ({reason})" if reason
                                                                     else ""))
    return build_report([out], out / "report.html")


def _previous(out: Path) -> dict:
    """The record of an earlier campaign in `out`: a rerun of some stages keeps the
    others' entries."""
    try:
        record = json.loads((out / CAMPAIGN).read_text())
        return record if isinstance(record.get("stages"), list) else dict(stages=[])
    except (OSError, ValueError):
        return dict(stages=[])
