"""Suite 2, packing stability: the paper's bed packed in still water from the same
initial lattice and seed in every code (bedload.build.initial_bodies gives every code
the same bodies), then left alone for a quiet interval with no flow.

Per code: the kinetic-energy history (result.energy), the time to rest (the last frame
with a loose grain faster than bedload.constants.REST_SPEED), the maximum and mean speed
of the loose grains over the quiet interval, their drift over it, the solid fraction of
the packed bed and its mean coordination number (ncontact of the loose grains). The
quiet interval is the "sheared" stage of a scene with tau* = 0, so no flow acts.

What is judged against what:
* the settled bed is at rest in every code: speeds below REST_SPEED, a drift below
  REST_SPEED times the quiet interval, at rest before the packing ends (bounds);
* the packing's geometry: a 5-wide periodic bed packs as a hexagonal crystal, so the
  solid fraction agrees between codes to the bed's elastic compression, and the
  contacts between rows (each grain rests on two) count exactly 4 - 2 columns / N per
  grain;
* the path to rest (time to rest, the decay of the kinetic energy, the coordination
  number, which counts the weak contacts within a row that a row of columns grains in a
  width of columns diameters may or may not close): the packing is chaotic, so the
  round-off by which the engines' total normal spring differs from the incremental one
  grows through the first collisions into a different path. A path is one sample of the
  bed's statistics, so each engine's value is judged against the spread of an ensemble of
  native packings under the engines' law (ENSEMBLE seeds, the first the engines' own;
  the native run of the engine-equivalent case is its first member): within four of the
  ensemble's standard deviations of its mean, times sqrt(1 + 1/K) for the engine's own
  sample. Halving the friction coefficient moves none of these beyond that spread (the
  mutant friction-halved passes this suite: `bedload crosscheck --mutants
  friction-halved`): the impact suite is the one that tests friction.

Run for both laws (bedload.crosscheck.variants): the engine-equivalent one and (full
configuration) the model's.

The bed is the setup's (bedload.crosscheck.setup): the paper's at DT, or a user scene's
(its grains, contacts, columns, jitter and fixed row; its layers up to the
configuration's) at the scene's own time step, in its fluid at rest (dry where it has
none). A scene of explicit bodies has no bed to pack, and one without gravity none that
packs: the suite is skipped for them (skip).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..constants import REST_SPEED
from ..engines import NATIVE
from ..scene import Scene
from . import figures
from .setup import step_gap, still_bed, within_limits
from .variants import engine_equivalent, variant

NUMBER = 2
NAME = "packing"
TITLE = "Packing stability (same lattice and seed, still water, then a quiet interval)"

DT = 2e-6  # s: half the bed's critical step with Table 1 (bedload check: 3.65e-6 s)
FULL = dict(layers=14, packing=0.3, quiet=0.05, variants=("engine-equivalent", "model"))
QUICK = dict(layers=4, packing=0.25, quiet=0.02, variants=("engine-equivalent",))
EVERY = 1e-3  # s between frames
ENSEMBLE = 6  # native packings from seeds seed, seed + 1, ...: the spread of a path
DECAY = 1e-3  # the kinetic energy's decay is timed to this fraction of its peak
ROW_SPLIT = 0.25  # d: contacts whose centres differ less than this in y lie within a row


def bed_scene(quick: bool, base: Scene | None = None) -> Scene:
    """The setup's bed (the paper's: Table 1, 5 columns) packed in still water: tau* = 0,
    no turbulence; the quiet interval is its sheared stage."""
    cfg = QUICK if quick else FULL
    return within_limits(still_bed(base, cfg["layers"], DT, **{
        "time.packing": cfg["packing"], "time.duration": cfg["quiet"],
        "output.every": EVERY, "output.contacts": True}), base)


def skip(base: Scene) -> str:
    """Why the scene has no packing to test ("" where it has)."""
    if base.explicit:
        return "the scene places its grains as explicit bodies: it has no bed to pack"
    if base.run.gravity == 0:
        return "the scene has no gravity (run.gravity = 0): nothing packs its bed"
    return ""


def scenes(quick: bool, base: Scene | None = None) -> dict:
    bed = bed_scene(quick, base)
    return {f"bed-{v}": variant(bed, v) for v in (QUICK if quick else FULL)["variants"]}


def cases(quick: bool = False, base: Scene | None = None) -> list[str]:
    return list(scenes(quick, base))


def ensemble(quick: bool, base: Scene | None = None) -> dict:
    """{name: scene} of the native ensemble the engines' paths are judged against: the bed
    under the engine-equivalent law (the law the engines integrate) from ENSEMBLE seeds,
    the first the engines' own."""
    base = engine_equivalent(bed_scene(quick, base))
    return {f"ensemble@seed{base.run.seed + k}": base.replace(**{"run.seed": base.run.seed + k})
            for k in range(ENSEMBLE)}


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


def lattice_coordination(scene: Scene) -> float:
    """Contacts between rows per loose grain in the hexagonal packing: every loose grain
    rests on two below; the first row's lower contacts are with fixed grains, counted
    once."""
    n, cols = scene.n_loose, scene.bed.columns
    return (4.0 * n - 2.0 * cols) / n


def between_rows(contacts: pd.DataFrame, frame: pd.DataFrame, scene: Scene) -> float:
    """Contacts between rows per loose grain (a contact with a fixed grain counts once)."""
    y = frame.set_index("id")["y"]
    fixed = frame.set_index("id")["fixed"]
    dy = (y.loc[contacts["i"]].to_numpy() - y.loc[contacts["j"]].to_numpy())
    rows = contacts[np.abs(dy) > ROW_SPLIT * scene.particles.diameter]
    count = (~fixed.loc[rows["i"]].to_numpy()).sum() + (~fixed.loc[rows["j"]].to_numpy()).sum()
    return float(count / scene.n_loose)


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
    loose = packed[~packed["fixed"]]
    contacts = result.contacts
    return dict(t_rest=t_rest + scene.time.packing, t_decay=decay_time(e) + scene.time.packing,
                vmax_quiet=float(speed.max()),
                vmean_quiet=float(speed.mean()), drift=float(np.hypot(dx, dy).max()),
                solid_fraction=solid_fraction(packed, scene),
                coordination=float(loose["ncontact"].mean()),
                between_rows=between_rows(contacts[contacts["t"] == 0.0], packed, scene),
                coordination_quiet=float(quiet["ncontact"].mean()))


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


# the path's quantities: (key, tolerance, label, case, unit, resolution(scene)): the
# resolution (a frame, one contact) floors the ensemble's spread, which can be zero
PATH = (("t_rest", "packing.time_to_rest", "time to rest", "packing", "s",
         lambda scene: EVERY),
        ("t_decay", "packing.ke_decay", f"kinetic energy down to {DECAY:g} of its peak",
         "packing", "s", lambda scene: EVERY),
        ("coordination", "packing.coordination", "mean coordination number", "packed", "",
         lambda scene: 2.0 / scene.n_loose))


def run(ctx, cases=None):
    plan = {n: s for n, s in scenes(ctx.quick, ctx.base).items() if not cases or n in cases}
    step_gap(ctx, bed_scene(ctx.quick, ctx.base))
    # a member that a case of the plan already runs natively (the engine-equivalent bed,
    # seed 1) is read from that run, not run twice
    planned = {s.hash: n for n, s in plan.items()}
    members_plan = {planned.get(s.hash, n): s for n, s in ensemble(ctx.quick, ctx.base).items()}
    jobs = [j for n, s in plan.items() for j in ctx.jobs(n, s)]
    jobs += [j for n, s in members_plan.items() if n not in plan
             for j in ctx.jobs(n, s, (NATIVE,))]
    outcomes = ctx.run(jobs)
    rows, energies, members = [], {}, []
    for name, scene in members_plan.items():
        if name in plan:  # the case's own native run, recorded with the case below
            o = outcomes[name, NATIVE]
            if o.finished:
                members.append(measures(o.result, scene))
            continue
        for _, o in ctx.finished(outcomes, name):
            members.append(measures(o.result, scene))
            rows.append(dict(scene=name, code=NATIVE, seed=scene.run.seed, **members[-1]))
    for name, scene in plan.items():
        values = {}
        for code, o in ctx.finished(outcomes, name):
            values[code] = measures(o.result, scene)
            energies[name, code] = o.result.energy
            rows.append(dict(scene=name, code=code, seed=scene.run.seed, **values[code]))
        _compare(ctx, name, scene, values, pd.DataFrame(members))
    ctx.table("packing", pd.DataFrame(rows))
    figures.packing(ctx, plan, energies)


def _compare(ctx, name, scene, values, members: pd.DataFrame):
    quiet = scene.time.duration
    hex_phi = hexagonal_fraction(scene)
    strain = compression(scene)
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
        ctx.report(quantity="solid fraction against the hexagonal packing",
                   value=v["solid_fraction"], reference=hex_phi,
                   reference_kind="hexagonal lattice", **dict(common, case="packed"))
        ctx.compare("packing.lattice_contacts", quantity="contacts between rows per grain",
                    value=v["between_rows"], reference=lattice_coordination(scene),
                    reference_kind="hexagonal lattice", scale=1.0 / scene.n_loose,
                    **dict(common, case="packed"))
        if code == NATIVE or NATIVE not in values:
            continue
        common = dict(test=name, code=code, scene=scene)
        ctx.compare("packing.solid_fraction", quantity="solid fraction", case="packed",
                    value=v["solid_fraction"], reference=values[NATIVE]["solid_fraction"],
                    scale=strain * hex_phi, reference_kind=NATIVE, **common)
        if len(members) < 3:
            ctx.gap(name, f"{code}'s path to rest", f"{len(members)} native packings "
                    f"finished: no spread to judge a path against")
            continue
        for key, tolerance, label, case, unit, resolution in PATH:
            spread = max(float(members[key].std(ddof=1)), resolution(scene)) * \
                math.sqrt(1.0 + 1.0 / len(members))
            ctx.compare(tolerance, quantity=label, case=case, value=v[key],
                        reference=float(members[key].mean()), norm=spread,
                        reference_kind=f"native ensemble of {len(members)}", unit=unit,
                        note=f"ensemble sd {members[key].std(ddof=1):.3g}", **common)
