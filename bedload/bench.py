"""`bedload bench`: speed and memory of the native model on named cases.

Every case runs through `bedload.run` (frames and chunks written, as a user's run is)
into a temporary directory; the time reported is the wall time of the sheared stage
from `meta.json`, so start-up and compilation are not counted (the kernels are warmed
first).

The cost of a particle-step depends on the state of the bed (a packed grain has more
contacts than a moving one), so the scale cases "scale-N" compare sizes in one state:
N grains are copies of one packed paper bed side by side, and every size runs the same
SCALE_STEPS steps of the sheared flow from rest, with one frame at their end. A small
bed repeats its run (up to SCALE_WORK particle-steps, at most ten runs) and keeps the
fastest, so that it is timed over long enough.

The case "startup" times two new processes from their start to their first steps of
the paper scene's two kernels (packing, sheared), with Numba's cache in an empty
folder: the first compiles the kernels, the second finds them cached.

`--engines` adds YADE and LIGGGHTS: the marginal cost of their fluid forcing (fluid on
against fluid off on the packed paper bed, 74 and 9990 grains, each LIGGGHTS route), and a
contacts-only bed of 3996 grains on one and two ranks, each group run in alternation.
`--json` prints a list of records with the keys of COLUMNS (bedload.formats.BENCH_COLUMNS,
which the report reads; documented in README).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path

from . import data
from .placement import tiled
from .engines import NATIVE, engine_module, liggghts, run, yade
from .errors import BedloadError
from .formats import BENCH_COLUMNS as COLUMNS
from .scene import Scene, load_scene


@dataclass
class Record:
    case: str
    code: str
    n: int
    steps: int
    wall_s: float
    ns_per_particle_step: float
    state_bytes_per_particle: float
    peak_rss_mb: float
    threads: int


def paper_scene() -> Scene:
    return load_scene(data.scene_path("paper_tau1.50"))


def packed_bed(scene: Scene, workdir: Path):
    """Pack the paper bed once natively: (x, y, fixed) with y in flow coordinates."""
    packing = scene.replace(**{"time.duration": 0.0, "fluid.shields": 0.0,
                               "turbulence.enabled": False})
    result = run(packing, out=workdir / "packing", overwrite=True)
    f = result.frames
    last = f[f["t"] == f["t"].max()].sort_values("id")
    return last["x"].to_numpy(), last["y"].to_numpy(), last["fixed"].to_numpy()


SCALE_STEPS = 5000  # steps of every scale case from rest (10 ms of the paper scene)
SCALE_WORK = 1e7  # particle-steps a small scale case repeats its run up to
# 74 -> 10^5 grains at most; 2 threads at least; the two-way column on the paper bed at most
SCALE_TARGETS = {"size": 1.2, "threads": 1.8, "two_way": 1.15}


def cases(quick: bool):
    """(name, scene changes, copies of the 5-wide bed, sheared steps, threads, runs).
    "full-at-rest", "packing-only" and "collision-only" keep the packed bed's grains
    and contacts (no flow moves them) and differ only in what their kernels hold: full
    physics, then no fluid, then no gravity and no friction either. "paper-two-way" is
    "paper" with the fluid column of two-way coupling (bedload.native.coupling) in place
    of the log law, the same steps from the same bed. The scale cases run
    the same steps at every size from the same packed start (module docstring), two
    threads beside one from 7400 grains."""
    full = {}
    at_rest = {"fluid.shields": 0.0}
    packing_only = {"fluid.enabled": False, "turbulence.enabled": False}
    collision_only = {**packing_only, "run.gravity": 0.0, "contact.mu": 0.0}
    small = 200_000 if not quick else 20_000
    out = [("paper", full, 1, small, 1, 1),
           ("paper-two-way", {"fluid.coupling": "two-way"}, 1, small, 1, 1),
           ("full-at-rest", at_rest, 1, small, 1, 1),
           ("packing-only", packing_only, 1, small, 1, 1),
           ("collision-only", collision_only, 1, small, 1, 1)]
    base = paper_scene()
    steps = SCALE_STEPS // 5 if quick else SCALE_STEPS
    one_frame = {"output.every": steps * base.time.dt}
    for copies in (1, 10, 100) if quick else (1, 10, 100, 1352):
        n = copies * base.n_particles
        runs = int(min(10, max(1, round(SCALE_WORK / (n * steps)))))
        out.append((f"scale-{n}", one_frame, copies, steps, 1, runs))
        if copies >= 100:
            out.append((f"scale-{n}", one_frame, copies, steps, 2, runs))
    return out


def scale_ratios(records):
    """(what, ratio, target, met) of the native cases: the cost per particle-step of the
    largest scale bed over the smallest's (one thread), one thread's over two threads' on
    the largest, and the paper case's two-way over its one-way."""
    cost = {(r.n, r.threads): r.ns_per_particle_step for r in records
            if r.case.startswith("scale-")}
    one = sorted(n for n, threads in cost if threads == 1)
    out = []
    if len(one) > 1:
        ratio = cost[one[-1], 1] / cost[one[0], 1]
        out.append((f"{one[0]} -> {one[-1]} grains", ratio, SCALE_TARGETS["size"],
                    ratio <= SCALE_TARGETS["size"]))
    two = sorted(n for n, threads in cost if threads == 2)
    if two and (two[-1], 1) in cost:
        ratio = cost[two[-1], 1] / cost[two[-1], 2]
        out.append((f"two threads at {two[-1]}", ratio, SCALE_TARGETS["threads"],
                    ratio >= SCALE_TARGETS["threads"]))
    paper = {r.case: r.ns_per_particle_step for r in records
             if r.case in ("paper", "paper-two-way") and r.threads == 1}
    if len(paper) == 2:
        ratio = paper["paper-two-way"] / paper["paper"]
        out.append(("two-way coupling, paper bed", ratio, SCALE_TARGETS["two_way"],
                    ratio <= SCALE_TARGETS["two_way"]))
    return out


def _state_bytes(scene: Scene, threads: int) -> float:
    """Bytes per particle of the model's state and the kernel's work arrays."""
    from .native.kernel import work_arrays
    from .native.run import NativeModel
    model = NativeModel(scene)
    arrays = [*model.grains, *model.pairs, model.fixed, *(model.turb or ())[:-1],
              *work_arrays(model.pairs, model.n, threads)]
    return sum(a.nbytes for a in arrays) / model.n


def _measure(code, name, scene, tmp, threads=1, runs=1):
    """One timed run of `scene` with `code` (native, yade, liggghts). For the native
    model the sheared stage's wall time, the fastest of `runs` runs; for an engine its
    whole run, start-up included (0.3-0.5 s), so engine cases use enough steps to dwarf
    it."""
    steps = round(scene.time.duration / scene.time.dt)
    if code == NATIVE:
        run(scene.replace(**{"time.duration": 10 * scene.time.dt}), out=tmp / "warm",
            overwrite=True, threads=threads)  # compile outside the timing
        wall = min(run(scene, out=tmp / name, overwrite=True, threads=threads)
                   .meta["stages"]["sheared"]["wall_s"] for _ in range(runs))
        state = _state_bytes(scene, threads)
    else:
        result = run(scene, engine=code, out=tmp / f"{name}-{code}", overwrite=True,
                     **{engine_module(code).PARALLEL: threads})
        wall = result.meta["wall_time_s"]
        state = float("nan")
    return Record(case=name, code=code, n=scene.n_particles, steps=steps, wall_s=wall,
                  ns_per_particle_step=1e9 * wall / (steps * scene.n_particles),
                  state_bytes_per_particle=state,
                  peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  threads=threads)


# A new process: import, build the paper scene's model, one packing and one sheared step
# (the two kernels a paper run needs), then print the wall clock.
FIRST_STEPS = """
import sys, time
from bedload.native.run import NativeModel
from bedload.scene import load_scene
model = NativeModel(load_scene(sys.argv[1]))
model.advance(1, -model.dt, model.fluid_block(True), None)
model.advance(1, 0.0, model.fluid_block(False), model.turb)
print(time.time())
"""


def _startup(tmp: Path):
    """Records "startup-cold" and "startup-warm": wall seconds from the start of a new
    process to its first steps of both paper kernels, on an empty, then a filled Numba
    cache."""
    scene = paper_scene()
    path = scene.save(tmp / "startup.toml")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / "numba-cache")}
    records = []
    for name in ("startup-cold", "startup-warm"):
        started = time.time()
        out = subprocess.run([sys.executable, "-c", FIRST_STEPS, str(path)], env=env,
                             check=True, capture_output=True, text=True).stdout
        records.append(Record(
            case=name, code=NATIVE, n=scene.n_particles, steps=2,
            wall_s=float(out.split()[-1]) - started, ns_per_particle_step=float("nan"),
            state_bytes_per_particle=float("nan"),
            peak_rss_mb=resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
            threads=1))
    return records


def engine_cases(quick: bool):
    """(name, scene changes, copies, steps, [(code, threads), ...]) for --engines: whole
    runs, start-up included."""
    dry = {"fluid.enabled": False, "turbulence.enabled": False}
    codes = [(NATIVE, 1), (liggghts.NAME, 1), (yade.NAME, 1)]
    return [("paper", {}, 1, 5_000 if quick else 20_000, codes),
            ("packing-only", dry, 1, 20_000 if quick else 100_000, codes),
            ("bed-4000", dry, 54, 500 if quick else 2_000,
             [(NATIVE, 1), (NATIVE, 2), (liggghts.NAME, 1), (liggghts.NAME, 2)])]


# The engines' fluid forcing: the marginal cost per particle-step of the paper bed at
# tau* = 0.5 with the fluid on (drag, added mass, flow, turbulence) and off (contacts and
# gravity), from the difference of a short and a longer sheared run so that start-up
# cancels; each route of each engine, in CPU time.
FLUID_ON = {"fluid.shields": 0.5, "time.dt": 2e-6}
FLUID_OFF = {**FLUID_ON, "fluid.enabled": False, "turbulence.enabled": False}
FLUID_ROUTES = ((liggghts.NAME, {"route": "fix"}), (liggghts.NAME, {"route": "deck"}),
                (yade.NAME, {}))
FLUID_TARGETS = {liggghts.NAME: 1.5, yade.NAME: 2.0}  # fluid on / off, at most


def fluid_cases(quick: bool):
    """(name, copies of the 5-wide bed, short and long sheared steps)."""
    return [("bed-74", 1, (2_000, 7_000) if quick else (20_000, 70_000)),
            ("bed-9990", 135, (20, 80) if quick else (100, 400))]


def _code_name(code: str, options: dict) -> str:
    return "-".join([code, *options.values()])


def _cpu_seconds(scene, code, options, out) -> float:
    """User + system seconds of the engine process (a one-thread engine: its run time,
    whatever else the machine is doing)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    run(scene, engine=code, out=out, overwrite=True, **options)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _marginal(code, options, name, scenes, steps, tmp):
    """The engine CPU time of the steps a long run has beyond a short one (start-up
    cancels)."""
    out = tmp / f"{name}-{_code_name(code, options)}"
    short, long = (_cpu_seconds(scene, code, options, out) for scene in scenes)
    n, extra = scenes[0].n_particles, steps[1] - steps[0]
    wall = long - short
    return Record(case=name, code=_code_name(code, options), n=n, steps=extra, wall_s=wall,
                  ns_per_particle_step=1e9 * wall / (extra * n),
                  state_bytes_per_particle=float("nan"),
                  peak_rss_mb=resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
                  threads=1)


def fluid_ratios(records):
    """(code, bed, fluid-on ns, fluid-off ns, ratio, target) for each measured pair."""
    by = {(r.code, r.case): r.ns_per_particle_step for r in records}
    out = []
    for (code, case), on in by.items():
        bed = case.removesuffix("-fluid")
        if case.endswith("-fluid") and (code, bed + "-dry") in by:
            off = by[(code, bed + "-dry")]
            out.append((code, bed, on, off, on / off, FLUID_TARGETS[code.split("-")[0]]))
    return out


def _fastest(runs, rounds: int):
    """Each of runs, (key, measure), `rounds` times in alternation: its fastest record."""
    best = {}
    for _ in range(rounds):
        for key, measure in runs:
            rec = measure()
            if key not in best or rec.wall_s < best[key].wall_s:
                best[key] = rec
    return list(best.values())


def bench(quick: bool = False, only=None, engines: bool = False, rounds: int = 2):
    """Native cases; with engines, the engine cases too. Each is run `rounds` times in
    alternation with the others of its group and its fastest run kept, so the ratios
    hold on a noisy machine."""
    base = paper_scene()
    records = []
    with tempfile.TemporaryDirectory(prefix="bedload-bench-") as tmp:
        tmp = Path(tmp)
        bed = packed_bed(base, tmp)

        def scene_of(changes, copies, steps):
            dt = changes.get("time.dt", base.time.dt)
            return tiled(base, bed, copies, **changes, **{"time.duration": steps * dt})

        records += _fastest([
            ((name, threads), partial(_measure, NATIVE, name,
                                      scene_of(changes, copies, steps), tmp, threads, runs))
            for name, changes, copies, steps, threads, runs in cases(quick)
            if not only or name in only], rounds)
        for name, copies, steps in (fluid_cases(quick) if engines else []):
            if only and name not in only:
                continue
            group = []
            for label, changes in (("fluid", FLUID_ON), ("dry", FLUID_OFF)):
                scenes = [scene_of(changes, copies, n) for n in steps]
                group += [((code, label, *options.values()),
                           partial(_marginal, code, options, f"{name}-{label}", scenes, steps,
                                   tmp)) for code, options in FLUID_ROUTES]
            records += _fastest(group, rounds)
        for name, changes, copies, steps, codes in (engine_cases(quick) if engines else []):
            if not only or name in only:
                scene = scene_of(changes, copies, steps)
                records += _fastest([((code, threads), partial(_measure, code, name, scene,
                                                               tmp, threads))
                                     for code, threads in codes], rounds)
        if not only or "startup" in only:
            records += _startup(tmp)
    return records


def format_table(records) -> str:
    head = f"{'case':<16}{'code':<9}{'N':>8}{'steps':>9}{'wall s':>9}{'ns/p-step':>11}" \
           f"{'B/particle':>12}{'peak MB':>9}{'threads':>8}"
    rows = [head] + [
        f"{r.case:<16}{r.code:<9}{r.n:>8}{r.steps:>9}{r.wall_s:>9.2f}"
        f"{r.ns_per_particle_step:>11.1f}{r.state_bytes_per_particle:>12.0f}"
        f"{r.peak_rss_mb:>9.0f}{r.threads:>8}" for r in records]
    return "\n".join(rows)


def main(args):
    started = time.perf_counter()
    if args.rounds < 1:
        raise BedloadError(f"--rounds {args.rounds}: at least one round")
    records = bench(quick=args.quick, only=args.case, engines=args.engines,
                    rounds=args.rounds)
    if args.json:
        print(json.dumps([asdict(r) for r in records], indent=1))
    else:
        print(format_table(records))
        ratios = fluid_ratios(records)
        if ratios:
            print("fluid cases: marginal engine CPU seconds (user + system) of the steps a "
                  "long run has beyond a short one")
        for code, bed, on, off, ratio, target in ratios:
            verdict = "met" if ratio <= target else f"missed by {ratio / target:.2f}x"
            print(f"{code:<14} {bed:<9} fluid on {on:8.0f} ns, off {off:8.0f} ns per "
                  f"particle-step (marginal): {ratio:5.2f}x (target {target:g}x, {verdict})")
        for what, ratio, target, met in scale_ratios(records):
            verdict = "met" if met else "missed"
            print(f"{NATIVE:<15}{what}: {ratio:5.2f}x (target {target:g}x, {verdict})")
        print(f"({time.perf_counter() - started:.0f} s in all)")
    return 0

