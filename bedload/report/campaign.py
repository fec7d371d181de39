"""`bedload validate`: the validation campaign of validation/campaign.toml, stage by
stage, then the report of everything it wrote.

The stages are the campaign's own (stability, work-precision, sensitivity) and other
`bedload` subcommands (sweep, crosscheck, bench, analyze), which run as child processes
through the CLI by name; a subcommand this installation does not have is recorded as
missing, and the report's sections say what it would have produced. Every stage's
wall time, status and command go into campaign.json beside the outputs, rewritten after
each stage, so a campaign stopped half-way reports what it finished.

    OUT/campaign.json      stages, machine, commit, the campaign file's path
    OUT/scenes/NAME.toml   the campaign's scenes, resolved (the report checks each)
    OUT/extremes.csv       the extreme cases run past the check (their runs are not kept)
    OUT/work_precision/    work_precision.csv
    OUT/sensitivity/NAME/  runs of the variants (and their analysis)
    OUT/sweep/, OUT/crosscheck/, OUT/bench.json   what those commands wrote
    OUT/logs/STAGE.log     each child process's output
    OUT/report.html
"""

from __future__ import annotations

import argparse
import copy
import datetime
import json
import subprocess
import sys
import tempfile
import time
import tomllib
from importlib.resources import files
from pathlib import Path

import numpy as np
import pandas as pd

from .. import data
from ..engines import run
from ..errors import BedloadError, ReportError, SceneError
from ..results import atomic_write, atomic_write_json
from ..scene import Scene, load_scene
from ..stability import verdict
from . import work_precision as wp
from .build import build_report
from .inputs import CAMPAIGN, EXTREMES, SCENES
from .provenance import machine, source

CAMPAIGN_FILE = files("bedload") / "validation" / "campaign.toml"
STAGES = ("stability", "work-precision", "bench", "sweep", "sensitivity", "crosscheck")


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
    return config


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


def subcommands() -> set:
    """The subcommands this installation's `bedload` has."""
    from ..cli import parser
    actions = [a for a in parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return set(actions[0].choices)


def bedload_command(args: list, log: Path, stdout: Path | None = None):
    """Run `bedload ARGS` as a child process; (status, reason). Its output goes to
    `log`, or, where `stdout` is given, its standard output there and its errors to
    `log`."""
    name = args[0]
    if name not in subcommands():
        return "missing", f"this bedload has no `{name}` command"
    log.parent.mkdir(parents=True, exist_ok=True)
    argv = [sys.executable, "-m", "bedload.cli", *[str(a) for a in args]]
    with open(log, "w") as err:
        if stdout is None:
            code = subprocess.run(argv, stdout=err, stderr=subprocess.STDOUT,
                                  stdin=subprocess.DEVNULL).returncode
        else:
            with open(stdout, "w") as out:
                code = subprocess.run(argv, stdout=out, stderr=err,
                                      stdin=subprocess.DEVNULL).returncode
    if code != 0:
        return "failed", f"exit code {code}; log {log}"
    return "done", ""


def analyze(run_dir: Path, log: Path):
    """`bedload analyze RUN_DIR --out RUN_DIR/analysis` where this bedload has the
    command (the report finds its outputs there); (status, reason)."""
    return bedload_command(["analyze", run_dir, "--out", Path(run_dir) / "analysis"], log)


def _command_line(args) -> str:
    return "bedload " + " ".join(str(a) for a in args)


# -- the stages -------------------------------------------------------------------------
def stage_stability(config, out: Path, progress):
    """The campaign's scenes written out (the report checks each), and the extreme cases
    run forced: each code's outcome beside the check's verdict."""
    names = config.get("stability", {}).get("scenes") or data.scene_names()
    (out / SCENES).mkdir(parents=True, exist_ok=True)
    for name in names:
        load_scene(data.scene_path(name)).save(out / SCENES / f"{name}.toml")
    rows = []
    with tempfile.TemporaryDirectory(prefix="bedload-extremes-") as tmp:
        for case in config.get("stability", {}).get("extreme", []):
            scene = load_scene(data.scene_path(case["scene"])).replace(**case.get("set", {}))
            scene.save(out / SCENES / f"{_slug(case['name'])}.toml")
            ok, worst = verdict(scene)
            for code in case.get("codes", config["campaign"]["codes"]):
                progress(f"stability: {case['name']} in {code}")
                why = wp.unavailable(code)
                outcome, detail = ("missing", why) if why else \
                    _forced(scene, code, Path(tmp) / _slug(case["name"]) / code)
                rows.append(dict(case=case["name"], code=code, dt=scene.time.dt,
                                 dt_crit=worst["dt_crit"],
                                 predicted="stable" if ok else "unstable",
                                 outcome=outcome, detail=detail))
    table = pd.DataFrame(rows, columns=["case", "code", "dt", "dt_crit", "predicted", "outcome",
                                        "detail"]).to_csv(index=False).encode()
    atomic_write(out / EXTREMES, lambda fh: fh.write(table))
    return "done", "", f"{len(names)} scenes, {len(rows)} extreme runs"


def _forced(scene: Scene, code: str, target: Path):
    """Run past the check: (outcome, detail), the outcome one of "stable" (it finished
    and its bed came to rest in the packing), "inaccurate" (it finished, the bed did not
    come to rest), "blew up", "failed"."""
    try:
        result = run(scene, engine=code, out=target, force=True, overwrite=True)
    except BedloadError as exc:
        first = str(exc).splitlines()[0]
        return ("blew up" if "blow-up" in first or "not finite" in first else "failed"), first
    loose = result.frames[~result.frames["fixed"]]
    speed = float(np.hypot(loose["vx"], loose["vy"]).max()) if len(loose) else 0.0
    packing = result.meta.get("packing")
    if packing is None:
        return "stable", f"finished; top speed {speed:.3g} m/s"
    outcome = "stable" if packing["at_rest"] else "inaccurate"
    return outcome, (f"finished; top speed {speed:.3g} m/s; after {packing['duration']:g} s "
                     f"of packing the fastest grain moves at {packing['vmax_final']:.2g} m/s "
                     f"(at rest below {packing['rest_speed']:g})")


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
        [a for case in table.get("cases", []) for a in ("--case", case)]
    progress(_command_line(args))
    status, reason = bedload_command(args, out / "logs" / "bench.log", stdout=out / "bench.json")
    if status != "done":
        (out / "bench.json").unlink(missing_ok=True)
    return status, reason, _command_line(args)


def stage_sweep(config, out: Path, progress):
    t = config["sweep"]
    args = ["sweep", "--cases", ",".join(t["cases"]), "--seeds", t["seeds"],
            "--engines", ",".join(t.get("engines", config["campaign"]["codes"])),
            "--duration", t["duration"], "--jobs", t.get("jobs", 2), "--out", out / "sweep"]
    progress(_command_line(args))
    return (*bedload_command(args, out / "logs" / "sweep.log"),
            _command_line(args))


def stage_crosscheck(config, out: Path, progress):
    t = config["crosscheck"]
    args = ["crosscheck", *t["suites"], "--engines",
            ",".join(t.get("engines", config["campaign"]["codes"]))] + \
        (["--quick"] if t.get("quick") else []) + ["--out", out / "crosscheck"]
    progress(_command_line(args))
    return (*bedload_command(args, out / "logs" / "crosscheck.log"),
            _command_line(args))


def stage_sensitivity(config, out: Path, progress):
    """The paper's case and its variants (scene keys changed), run natively and analysed
    (`bedload analyze`, where this bedload has it)."""
    t = config["sensitivity"]
    base = load_scene(data.scene_path(t["case"])).replace(**t.get("set", {}))
    notes, ran = [], 0
    for variant in [{"name": "paper", "set": {}}] + t.get("variant", []):
        try:
            scene = base.replace(**variant["set"])
        except BedloadError as exc:
            notes.append(f"{variant['name']}: missing ({exc})")
            continue
        target = out / "sensitivity" / _slug(variant["name"])
        progress(f"sensitivity: {variant['name']}")
        run(scene, out=target, overwrite=True)
        ran += 1
        status, reason = analyze(target, out / "logs" / f"analyze-{_slug(variant['name'])}.log")
        if status != "done":
            notes.append(f"{variant['name']}: analysis {status} ({reason})")
    status = "done" if not notes else "partial"
    return status, "; ".join(notes), f"{ran} runs of {t['case']}"


RUNNERS = {"stability": stage_stability, "work-precision": stage_work_precision,
           "bench": stage_bench, "sweep": stage_sweep, "sensitivity": stage_sensitivity,
           "crosscheck": stage_crosscheck}


def validate(out, campaign=None, quick: bool = False, only=None, progress=print) -> Path:
    """Run the campaign's stages (or those of `only`) into `out`, then build
    out/report.html from all that out holds; returns the report's path."""
    out = Path(out)
    config = load_campaign(campaign, quick)
    stages = [s for s in config["campaign"]["stages"] if not only or s in only]
    for name in only or ():
        if name not in STAGES:
            raise ReportError(f"--only {name}: no such stage (stages: {', '.join(STAGES)})")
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
