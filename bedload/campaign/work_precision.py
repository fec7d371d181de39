"""The work-precision stage: each known-answer case (bedload.campaign.known_answers) at a
set of time steps in each code, its error against the closed form and the wall time of
the run, written to one CSV that the report's work-precision section reads
(docs/report.md).

The wall time is the run's own (meta.json `wall_time_s`): for an engine the whole
subprocess, start-up included, which is what a user of that engine pays, and for the
short impacts (tens of steps) nearly all start-up. The cost of the steps themselves is
the marginal time: once per case and code, a long run of the case's scene (at least
TIMING_STEPS steps) less a short one (SHORT of its steps) gives the cost of a
particle-step with start-up cancelled, and a run's marginal time is that cost times its
own particle-steps; the error is plotted against it. The native kernels are compiled by
a run outside the timing first.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pandas as pd

from ..engines import NATIVE, engine_module, run
from ..errors import BlowUpError, EngineError, UnstableError
from ..results import atomic_write
from .known_answers import CASES, COPIES

FILE = "work_precision.csv"
COLUMNS = ("case", "setup", "quantity", "reference", "code", "code_version", "dt", "steps",
           "n_particles", "wall_s", "marginal_s", "ns_per_particle_step", "timing_steps",
           "timing_long_s", "timing_short_s", "measured", "exact", "error", "tolerance",
           "tolerance_source", "status", "scene_hash")
TIMING_STEPS = 4000  # steps of the long timing run at least
SHORT = 0.125  # the short timing run's share of the long one's steps (at least one step)


def unavailable(code: str) -> str | None:
    """Why `code` cannot run on this machine (the engine's own message), or None."""
    if code == NATIVE:
        return None
    try:
        engine_module(code).command(1)
    except EngineError as exc:
        return str(exc)
    return None


def measure_case(case, code: str, dts, workdir: Path, copies: int = COPIES) -> list[dict]:
    """Rows of one case in one code, coarsest dt first. An engine that cannot run here
    gives one row per quantity with its reason; a run that fails, blows up or is refused
    gives its reason at that dt, and the finer ones still run."""
    what = dict(case=case.name, setup=case.setup, reference=case.reference, code=code)
    why = unavailable(code)
    if why is not None:
        return [dict(what, quantity=q, status=f"missing: {why}") for q in case.tolerance]
    rows = []
    if code == NATIVE:  # compile the kernels outside the timing, on a few steps
        scene = case.scene(max(dts), copies)
        few = {"time.duration": min(10 * scene.time.dt, scene.time.duration)}
        if not scene.explicit:
            few["time.packing"] = min(10 * scene.time.dt, scene.time.packing)
        run(scene.replace(**few), out=workdir / "warm", overwrite=True)
    runs = {}
    for dt in sorted(dts, reverse=True):
        try:
            runs[dt] = run(case.scene(dt, copies), engine=code, out=workdir / f"{code}-{dt:g}",
                           overwrite=True)
        except (BlowUpError, EngineError, UnstableError) as exc:
            runs[dt] = exc
    coarsest = runs[max(dts)]
    timing = step_cost(case.scene(max(dts), copies), code, workdir / "timing",
                       None if isinstance(coarsest, Exception) else coarsest.meta)
    for dt, result in runs.items():
        scene = case.scene(dt, copies)
        base = dict(what, dt=dt, scene_hash=scene.hash, n_particles=scene.n_particles)
        if isinstance(result, Exception):
            rows += [dict(base, quantity=q, status=f"failed: {result}") for q in case.tolerance]
            continue
        meta = result.meta
        pps = timing["ns_per_particle_step"]
        cost = dict(timing, marginal_s=1e-9 * pps * meta["steps"] * scene.n_particles)
        for quantity, (measured, exact, error) in case.measure(result, scene, code).items():
            tol, source = case.tolerance[quantity]
            rows.append(dict(base, quantity=quantity, code_version=meta.get("engine_version"),
                             steps=meta["steps"], wall_s=meta["wall_time_s"], **cost,
                             measured=measured, exact=exact, error=error, tolerance=tol,
                             tolerance_source=source, status="ok"))
    return rows


def shortened(scene, share: float):
    """The scene with each stage cut to `share` of its steps (at least one), frames at
    most as far apart as the sheared stage is long."""
    dt = scene.time.dt
    keys = {"time.duration": max(1, round(share * scene.time.duration / dt)) * dt}
    if not scene.explicit and scene.time.packing > 0:
        keys["time.packing"] = max(1, round(share * scene.time.packing / dt)) * dt
    keys["output.every"] = min(scene.output.every, keys["time.duration"])
    return scene.replace(**keys)


def step_cost(scene, code: str, out: Path, ran: dict | None = None) -> dict:
    """The marginal cost of a particle-step of `scene` in `code`: a run of at least
    TIMING_STEPS steps (the sheared stage lengthened) less one of SHORT of its steps, so
    that start-up, reading the inputs and writing the first frames cancel. `ran`: the
    meta.json of a run of `scene` already made, the long run where `scene` has
    TIMING_STEPS steps or more (a case's coarsest step is not run twice). NaN where a
    timing run fails or the difference is not positive."""
    dt = scene.time.dt
    steps = sum(round(t / dt) for t in (scene.time.duration, 0.0 if scene.explicit
                                        else scene.time.packing))
    long = scene if steps >= TIMING_STEPS else scene.replace(**{
        "time.duration": scene.time.duration + (TIMING_STEPS - steps) * dt})
    nan = dict(ns_per_particle_step=math.nan, timing_steps=None, timing_long_s=math.nan,
               timing_short_s=math.nan)
    try:
        a = ran if ran is not None and long is scene else \
            run(long, engine=code, out=out / "long", overwrite=True).meta
        b = run(shortened(long, SHORT), engine=code, out=out / "short", overwrite=True).meta
    except (BlowUpError, EngineError, UnstableError):
        return nan
    extra, cost = a["steps"] - b["steps"], a["wall_time_s"] - b["wall_time_s"]
    found = dict(timing_steps=f"{a['steps']} - {b['steps']}", timing_long_s=a["wall_time_s"],
                 timing_short_s=b["wall_time_s"])
    if extra <= 0 or not cost > 0:
        return dict(nan, **found)
    return dict(found, ns_per_particle_step=1e9 * cost / (extra * scene.n_particles))


def work_precision(out_dir, cases: dict, codes, copies: int = COPIES, progress=None) -> Path:
    """Run `cases` ({case name: [dt, ...]}) in every code of `codes`, `copies` grains or
    pairs per scene (bedload.campaign.known_answers); write and return
    out_dir/work_precision.csv. The CSV is rewritten after each case, so a stopped stage
    leaves the cases it finished."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / FILE
    rows = []
    with tempfile.TemporaryDirectory(prefix="bedload-wp-") as tmp:
        for name, dts in cases.items():
            for code in codes:
                if progress:
                    progress(f"work-precision: {name} in {code} at dt = "
                             + ", ".join(f"{dt:g}" for dt in dts))
                rows += measure_case(CASES[name], code, dts, Path(tmp) / name, copies)
                write(rows, path)
    return path


def write(rows: list[dict], path: Path):
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    text = table.to_csv(index=False).encode()
    atomic_write(path, lambda fh: fh.write(text))

