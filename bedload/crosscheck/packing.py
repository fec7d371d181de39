"""Suite 2, packing stability: a bed packed in still water from the same initial grains
and seed in every code (bedload.placement.initial_bodies gives every code the same bodies),
then left alone for a quiet interval with no flow.

The beds (preparations()): the setup's own ("bed-<law>", under the engine-equivalent law
and, full configuration, the model's) and, for the paper's setup in the full
configuration, the disordered bed: a deposition on a fixed row raised at random by
multiples of d/12 ("deposition-engine-equivalent", under the engines' law alone; it
packs for Scene.deposition_packing rounded up to PACKING_STEP). With `--scene` the
setup's own bed is the scene's, packed as the scene prepares it.

Per code: the kinetic-energy history (result.energy), the time to rest (the last frame
with a loose grain faster than bedload.constants.REST_SPEED), the maximum and mean speed
of the loose grains over the quiet interval, their drift over it, the solid fraction of
the packed bed (grain area between the fixed row's centre line and the top layer's mean
centre), and the bed's measures at the end of the packing (bedload.analysis.bed: mean
|psi_6|, coordination number, bulk solid fraction, surface roughness, mean exposure of
the surface grains). The quiet interval is the "sheared" stage of a scene with tau* = 0,
so no flow acts.

What is judged against what:
* the settled bed is at rest in every code: speeds below REST_SPEED, a drift below
  REST_SPEED times the quiet interval, at rest before the packing ends (bounds);
* a crystal (a lattice on a level fixed row): its solid fraction agrees with the native
  model's to the bed's elastic compression, as two beds of one structure do;
* the path to rest (time to rest, the decay of the kinetic energy) and the bed's
  measures (ENSEMBLE_QUANTITIES): the packing is chaotic, so the round-off by which the
  engines' total normal spring differs from the incremental one grows through the first
  collisions into a different path, and the coordination number counts the weak
  contacts within a row that a row of columns grains in a width of columns diameters may
  or may not close; a disordered bed is one draw of its structure. A path and a bed are
  one sample of the bed's statistics, so each engine's value is judged against the spread
  of an ensemble of native packings of its preparation under the engines' law (ENSEMBLE
  seeds, the first the engines' own; the native run of the engine-equivalent case is its
  first member): within four of the ensemble's standard deviations of its mean, the
  spread floored at the quantity's resolution, times sqrt(1 + 1/K) for the engine's own
  sample (judge_ensemble). Halving the friction coefficient moves none of these beyond
  that spread on the quick bed (the mutant friction-halved passes this suite: `bedload
  crosscheck --mutants friction-halved`): the impact suite is the one that tests
  friction.

The bed is the setup's (bedload.crosscheck.setup): the paper's at DT, or a user scene's
(its grains, contacts, columns, preparation and fixed row; its layers up to the
configuration's) at the scene's own time step, in its fluid at rest (dry where it has
none). A scene of explicit bodies has no bed to pack, and one without gravity none that
packs: the suite is skipped for them (skip).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..analysis.bed import measure_result
from ..constants import REST_SPEED
from ..engines import NATIVE
from ..scene import Scene
from . import figures
from .setup import physics, step_gap, still_bed, within_limits
from .variants import engine_equivalent, variant

NUMBER = 2
NAME = "packing"
TITLE = "Packing stability (same grains and seed, still water, then a quiet interval)"

DT = 2e-6  # s: half the bed's critical step with Table 1 (bedload check: 3.65e-6 s)
FULL = dict(layers=14, packing=0.3, quiet=0.05, variants=("engine-equivalent", "model"))
QUICK = dict(layers=4, packing=0.25, quiet=0.02, variants=("engine-equivalent",))
EVERY = 1e-3  # s between frames
ENSEMBLE = 6  # native packings from seeds seed, seed + 1, ...: the spread of a path
DECAY = 1e-3  # the kinetic energy's decay is timed to this fraction of its peak
# the disordered bed of the paper's setup: a deposition on random fixed heights (mean
# |psi_6| 0.58-0.85 for seeds 1-3, docs/model.md "Bed and packing")
DEPOSITION = {"bed.preparation": "deposition", "bed.fixed_heights": "random",
              "bed.jitter": None}
PACKING_STEP = 0.1  # s: a deposition packs for Scene.deposition_packing rounded up to this


def preparations(quick: bool, base: Scene | None = None) -> dict:
    """{prefix of the scenes' names: (bed keys, laws)}: the setup's own bed ("bed") under
    the configuration's laws and, for the paper's setup in the full configuration, the
    disordered deposition under the engines' law alone (one case and its ensemble)."""
    cfg = QUICK if quick else FULL
    beds = {"bed": ({}, cfg["variants"])}
    if base is None and not quick:
        beds["deposition"] = (DEPOSITION, ("engine-equivalent",))
    return beds


def bed_scene(quick: bool, base: Scene | None = None, preparation: dict | None = None) -> Scene:
    """The setup's bed (the paper's: Table 1, 5 columns) with the bed keys `preparation`,
    packed in still water: tau* = 0, no turbulence; the quiet interval is its sheared
    stage. A deposition packs at least Scene.deposition_packing, rounded up."""
    cfg = QUICK if quick else FULL
    keys = {"time.packing": cfg["packing"], "time.duration": cfg["quiet"],
            "output.every": EVERY, "output.contacts": True, **(preparation or {})}
    if keys.get("bed.preparation", physics(base).bed.preparation) == "deposition":
        # a deposition is refused a packing shorter than it needs, which depends on the
        # grains and layers alone: read it off the same bed prepared as a lattice
        lattice = still_bed(base, cfg["layers"], DT, **dict(
            keys, **{"bed.preparation": "lattice", "bed.jitter": None}))
        need = math.ceil(lattice.deposition_packing / PACKING_STEP)
        keys["time.packing"] = max(cfg["packing"], round(need * PACKING_STEP, 9))
    return within_limits(still_bed(base, cfg["layers"], DT, **keys), base)


def skip(base: Scene) -> str:
    """Why the scene has no packing to test ("" where it has)."""
    if base.explicit:
        return "the scene places its grains as explicit bodies: it has no bed to pack"
    if base.run.gravity == 0:
        return "the scene has no gravity (run.gravity = 0): nothing packs its bed"
    return ""


def scenes(quick: bool, base: Scene | None = None) -> dict:
    out = {}
    for prefix, (keys, laws) in preparations(quick, base).items():
        bed = bed_scene(quick, base, keys)
        out.update({f"{prefix}-{v}": variant(bed, v) for v in laws})
    return out


def cases(quick: bool = False, base: Scene | None = None) -> list[str]:
    return list(scenes(quick, base))


def ensembles(quick: bool, base: Scene | None = None) -> dict:
    """{prefix: {name: scene}}: per preparation, the native ensemble the engines' paths and
    beds are judged against: the bed under the engine-equivalent law (the law the engines
    integrate) from ENSEMBLE seeds, the first the engines' own."""
    out = {}
    for prefix, (keys, _) in preparations(quick, base).items():
        bed = engine_equivalent(bed_scene(quick, base, keys))
        out[prefix] = {f"{prefix}-ensemble@seed{bed.run.seed + k}":
                       bed.replace(**{"run.seed": bed.run.seed + k}) for k in range(ENSEMBLE)}
    return out


def band_area(yc, radius: float, lo: float, hi: float):
    """Area of each disk (centres yc) between the heights lo and hi."""
    def below(h):
        u = np.clip((h - np.asarray(yc, dtype=float)) / radius, -1.0, 1.0)
        return radius**2 * (np.arcsin(u) + u * np.sqrt(1.0 - u * u) + 0.5 * math.pi)
    return below(hi) - below(lo)


def solid_fraction(frame: pd.DataFrame, scene: Scene) -> float:
    """Area fraction of the grains between the centre line of the fixed row and the mean
    centre elevation of the top layer (its columns - 1 highest grains)."""
    r = 0.5 * scene.particles.diameter
    lo = frame.loc[frame["fixed"], "y"].mean()
    hi = frame.loc[~frame["fixed"], "y"].nlargest(scene.bed.columns - 1).mean()
    return float(band_area(frame["y"], r, lo, hi).sum() / (scene.width * (hi - lo)))


def hexagonal_fraction(scene: Scene) -> float:
    """The same measure on the hexagonal packing of the bed, each row sqrt(3)/2 d above
    the last (the top row holds columns - 1 grains)."""
    d, cols, layers = scene.particles.diameter, scene.bed.columns, scene.bed.layers
    y = [row * d * math.sqrt(3.0) / 2.0 for row in range(layers + 1)
         for _ in range(cols - 1 if row == layers else cols)]
    fixed = np.arange(len(y)) < cols
    frame = pd.DataFrame(dict(y=y, fixed=fixed))
    return solid_fraction(frame, scene)


def compression(scene: Scene) -> float:
    """Vertical strain of the bed under its own submerged weight: the bottom contacts
    carry the bed's weight per column on two contacts at 30 degrees from the vertical;
    the overlap grows linearly up the bed, so the mean strain is half the bottom
    overlap over the row spacing sqrt(3)/2 d."""
    per_contact = scene.n_loose * scene.weight / scene.bed.columns / (2.0 * math.cos(math.pi / 6))
    overlap = per_contact / scene.contact.kn
    return 0.5 * overlap / (math.sqrt(3.0) / 2.0 * scene.particles.diameter)


def shortening(scene: Scene) -> float:
    """The bed's elastic shortening under its weight, in d: the mean strain over the
    height of its layers, the most the weight moves a surface grain."""
    return compression(scene) * scene.bed.layers * math.sqrt(3.0) / 2.0


def crystal(scene: Scene) -> bool:
    """Whether the bed packs as a hexagonal crystal: a lattice on a level fixed row (or
    none) does (docs/model.md, "Bed and packing")."""
    return scene.bed.preparation == "lattice" and scene.fixed_lift == 0.0


def measures(result, scene: Scene) -> dict:
    """The suite's quantities of one run."""
    e = result.energy
    f = result.frames
    t_rest = time_to_rest(e, EVERY)
    quiet = f[(f["t"] >= 0.0) & ~f["fixed"]]
    speed = np.hypot(quiet["vx"], quiet["vy"])
    by_id = quiet.sort_values("t").groupby("id")
    dx = by_id["x_unwrapped"].last() - by_id["x_unwrapped"].first()
    dy = by_id["y"].last() - by_id["y"].first()
    packed = f[f["t"] == 0.0]
    bed = measure_result(result).record
    return dict(t_rest=t_rest + scene.time.packing, t_decay=decay_time(e) + scene.time.packing,
                vmax_quiet=float(speed.max()),
                vmean_quiet=float(speed.mean()), drift=float(np.hypot(dx, dy).max()),
                solid_fraction=solid_fraction(packed, scene),
                coordination_quiet=float(quiet["ncontact"].mean()),
                crystalline_fraction=bed["crystalline_fraction"],
                **{key: bed[key] for key, *_ in BED})


def time_to_rest(energy: pd.DataFrame, every: float) -> float:
    """The frame after the last one with a loose grain faster than REST_SPEED (the
    sheared stage's clock: the packing ends at t = 0), or the first frame if none is."""
    above = energy.loc[energy["vmax"] >= REST_SPEED, "t"]
    return float(above.max()) + every if len(above) else float(energy["t"].min())


def decay_time(energy: pd.DataFrame) -> float:
    """The first time after its peak at which the kinetic energy falls below DECAY of the
    peak (the sheared stage's clock: the packing ends at t = 0)."""
    ke, t = energy["ke"].to_numpy(), energy["t"].to_numpy()
    peak = int(ke.argmax())
    below = np.nonzero(ke[peak:] < DECAY * ke[peak])[0]
    return float(t[peak + below[0]]) if len(below) else float(t[-1])


# the quantities judged against the native ensemble: (key, tolerance, label, case, unit,
# resolution(scene)); the resolution floors the ensemble's spread, which can be zero (every
# seed packs the same crystal)
PATH = (("t_rest", "packing.time_to_rest", "time to rest", "packing", "s",
         lambda scene: EVERY),  # a frame
        ("t_decay", "packing.ke_decay", f"kinetic energy down to {DECAY:g} of its peak",
         "packing", "s", lambda scene: EVERY))
# the bed's measures (bedload.analysis.bed) at the end of the packing
BED = (("psi6_mean", "packing.psi6", "mean |psi_6| of the loose grains", "packed", "",
        lambda scene: 1.0 / scene.n_loose),  # one grain's order, from none to a crystal's
       ("coordination", "packing.coordination", "mean coordination number", "packed", "",
        lambda scene: 2.0 / scene.n_loose),  # one contact, counted by both its grains
       # the elastic compression, by which two beds of one structure differ
       ("solid_fraction_bulk", "packing.bulk_fraction", "bulk solid fraction", "packed", "",
        lambda scene: compression(scene) * hexagonal_fraction(scene)),
       ("roughness_d", "packing.roughness", "surface roughness", "packed", "d", shortening),
       # the exposed fraction's steepest slope (a chord d over the disk's pi d^2 / 4) times
       # the most the weight moves a surface grain
       ("exposure_mean", "packing.exposure", "mean exposed fraction of the surface grains",
        "packed", "", lambda scene: 4.0 / math.pi * shortening(scene)))
ENSEMBLE_QUANTITIES = PATH + BED


def run(ctx, cases=None):
    planned_scenes = {n: s for n, s in scenes(ctx.quick, ctx.base).items()
                      if not cases or n in cases}
    step_gap(ctx, bed_scene(ctx.quick, ctx.base))
    # a member that a planned case already runs natively (the engine-equivalent bed,
    # seed 1) is read from that run, not run twice; a preparation none of whose cases is
    # planned runs no ensemble
    planned = {s.hash: n for n, s in planned_scenes.items()}
    member_scenes = {prefix: {planned.get(s.hash, n): s for n, s in ens.items()}
                    for prefix, ens in ensembles(ctx.quick, ctx.base).items()
                    if any(preparation_of(n) == prefix for n in planned_scenes)}
    jobs = [j for n, s in planned_scenes.items() for j in ctx.jobs(n, s)]
    jobs += [j for ens in member_scenes.values() for n, s in ens.items() if n not in planned_scenes
             for j in ctx.jobs(n, s, (NATIVE,))]
    outcomes = ctx.run(jobs)
    rows, energies, members = [], {}, {}
    for prefix, ens in member_scenes.items():
        members[prefix] = []
        for name, scene in ens.items():
            if name in planned_scenes:  # the case's own native run, recorded with the case below
                o = outcomes[name, NATIVE]
                if o.finished:
                    members[prefix].append(measures(o.result, scene))
                continue
            for _, o in ctx.finished(outcomes, name):
                members[prefix].append(measures(o.result, scene))
                rows.append(row(name, NATIVE, scene, members[prefix][-1]))
    for name, scene in planned_scenes.items():
        values = {}
        for code, o in ctx.finished(outcomes, name):
            values[code] = measures(o.result, scene)
            energies[name, code] = o.result.energy
            rows.append(row(name, code, scene, values[code]))
        _compare(ctx, name, scene, values, pd.DataFrame(members[preparation_of(name)]))
    ctx.table("packing", pd.DataFrame(rows))
    figures.packing(ctx, planned_scenes, energies)


def preparation_of(name: str) -> str:
    """The prefix of a case's or member's name: its preparation (a key of preparations())."""
    return name.split("-", 1)[0]


def row(name: str, code: str, scene: Scene, values: dict) -> dict:
    """One run's line of the suite's table."""
    return dict(scene=name, code=code, seed=scene.run.seed,
                preparation=scene.bed.preparation, fixed_heights=scene.bed.fixed_heights,
                **values)


def _compare(ctx, name, scene, values, members: pd.DataFrame):
    quiet = scene.time.duration
    for code, v in values.items():
        common = dict(test=name, case="quiet interval", code=code, scene=scene)
        ctx.compare("packing.at_rest", quantity="max speed of the settled bed",
                    value=v["vmax_quiet"], reference=REST_SPEED, unit="m/s", **common)
        ctx.compare("packing.at_rest", quantity="mean speed of the settled bed",
                    value=v["vmean_quiet"], reference=REST_SPEED, unit="m/s", **common)
        ctx.compare("packing.drift", quantity="drift over the quiet interval",
                    value=v["drift"], reference=REST_SPEED * quiet, unit="m", **common)
        ctx.compare("packing.packing_time", quantity="time to rest (within the packing)",
                    value=v["t_rest"],
                    reference=scene.time.packing, unit="s",
                    **dict(common, case="packing"))
        if code == NATIVE or NATIVE not in values:
            continue
        if crystal(scene):
            ctx.compare("packing.solid_fraction", quantity="solid fraction", case="packed",
                        value=v["solid_fraction"],
                        reference=values[NATIVE]["solid_fraction"],
                        scale=compression(scene) * hexagonal_fraction(scene),
                        reference_kind=NATIVE, test=name, code=code, scene=scene)
        for quantity in ENSEMBLE_QUANTITIES:
            judge_ensemble(ctx, name, scene, code, v, members, quantity)


def judge_ensemble(ctx, name: str, scene: Scene, code: str, values: dict,
                   members: pd.DataFrame, quantity: tuple):
    """Judge `code`'s value of one of ENSEMBLE_QUANTITIES against the native ensemble
    `members` (one row a packing): |x - mean| over the ensemble's standard deviation,
    floored at the quantity's resolution, times sqrt(1 + 1/K). A measure the bed does not
    have (no bulk in a bed too thin; no psi_6 in a strip too narrow) is a gap."""
    key, tolerance, label, case, unit, resolution = quantity
    if values.get(key) is None:
        ctx.gap(name, f"{code}'s {label}", "this bed does not have it (bedload.analysis.bed)")
        return None
    sample = members[key].dropna().astype(float) if key in members else pd.Series(dtype=float)
    if len(sample) < 3:
        ctx.gap(name, f"{code}'s {label}", f"{len(sample)} native packings measured it: no "
                f"spread to judge it against")
        return None
    sd = float(sample.std(ddof=1))
    spread = max(sd, resolution(scene)) * math.sqrt(1.0 + 1.0 / len(sample))
    return ctx.compare(tolerance, quantity=label, case=case, value=values[key],
                       reference=float(sample.mean()), norm=spread,
                       reference_kind=f"native ensemble of {len(sample)}", unit=unit,
                       note=f"ensemble sd {sd:.3g}", test=name, code=code, scene=scene)
