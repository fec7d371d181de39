"""Suite 3, contact forces on one shared packing: the paper's bed is settled once by the
native model, written out as explicit bodies (as bedload.bench.tiled does: a [[body]]
per grain and domain.width), and loaded into every code with the overlaps it implies
(each code starts a contact at kn times its overlap and no tangential force). After a
short relax in still water, averaged over its second half:

* the load of the contacts on the fixed row against the submerged weight of the loose
  grains (scene.weight times their number);
* the force through each horizontal plane between two rows against the weight above it;
* the distribution of the contact normal forces (mean, spread, quantiles; a figure);
* pair by pair, the normal force of every contact all codes share, and each grain's
  number of contacts.

The loads are statics: whatever the law, a bed whose grains all move slower than v over
an interval T carries its weight to within 2 v / (g' T) (g' = weight / mass, the
momentum the grains above a plane can gain or lose). The pair forces are not: a packed
bed is hyperstatic, and the forces it settles into depend on how it relaxed, so a
difference beyond their tolerance is reported with the rows that make the relax differ.

The packing is the setup's bed (bedload.crosscheck.setup, as suite 2's: the paper's at
DT, or a user scene's at its own step); a scene with no packing (explicit bodies, no
gravity) skips the suite (packing.skip).
"""

from __future__ import annotations


import numpy as np
import pandas as pd

from ..placement import tiled
from ..engines import NATIVE
from ..scene import Scene
from . import figures
from .context import Job
from .packing import skip as no_packing
from .setup import step_gap, still_bed, within_limits
from .variants import VARIANTS, variant

NUMBER = 3
NAME = "contact_forces"
TITLE = "Contact forces on one shared packing (written out, loaded in every code)"

DT = 2e-6  # s, as suite 2
EVERY = 2e-5  # s between saved frames of the relax: 10 steps, many per period of the bed
# (of a scene at another step: 10 of its steps, relax_scenes)
FULL = dict(layers=14, packing=0.3, relax=0.01)
QUICK = dict(layers=4, packing=0.25, relax=0.004)
QUANTILES = (0.1, 0.25, 0.5, 0.75, 0.9)
ROW_GAP = 0.4  # d: a gap this large between sorted centre elevations starts a new row
ROW_SPLIT = 0.25  # d: contacts whose centres differ less than this in y lie within a row


def packing_scene(quick: bool, base: Scene | None = None) -> Scene:
    cfg = QUICK if quick else FULL
    return within_limits(still_bed(base, cfg["layers"], DT, **{
        "time.packing": cfg["packing"], "time.duration": 0.0, "output.every": 1e-3}), base)


def relax_scenes(packing: Scene, frame: pd.DataFrame, quick: bool,
                 base: Scene | None = None) -> dict:
    """The packed bed as explicit bodies at rest, one scene per law (within the check's
    limits for a user's scene: setup.within_limits)."""
    cfg = QUICK if quick else FULL
    f = frame.sort_values("id")
    bed = (f["x"].to_numpy(), f["y"].to_numpy(), f["fixed"].to_numpy())
    relax = within_limits(tiled(packing, bed, 1, **{
        "time.duration": cfg["relax"], "output.every": EVERY, "output.contacts": True}), base)
    relax = relax.replace(**{"output.every": EVERY * (relax.time.dt / DT)})
    return {f"relax-{v}": variant(relax, v) for v in VARIANTS}


def skip(base: Scene) -> str:
    """Why the scene has no packing to load ("" where it has: packing.skip)."""
    why = no_packing(base)
    return f"{why}, so no packing to load" if why else ""


def cases(quick: bool = False, base: Scene | None = None) -> list[str]:
    return ["settle"] + [f"relax-{v}" for v in VARIANTS]


# -- measures ---------------------------------------------------------------------------
def window(result, relax: float):
    """Frames and contacts of the second half of the relax."""
    f, c = result.frames, result.contacts
    return f[f["t"] >= 0.5 * relax], c[c["t"] >= 0.5 * relax]


def rows_of(frame: pd.DataFrame, d: float) -> pd.Series:
    """Row index of each grain (0: the fixed row), from gaps in the sorted elevations."""
    y = frame.set_index("id")["y"].sort_values()
    row = np.concatenate([[0], np.cumsum(np.diff(y.to_numpy()) > ROW_GAP * d)])
    return pd.Series(row, index=y.index)


def plane_forces(contacts: pd.DataFrame, row: pd.Series) -> pd.DataFrame:
    """Time-averaged upward force through the plane above each row k (on the grains
    of rows > k by those of rows <= k), per plane."""
    ri, rj = row.loc[contacts["i"]].to_numpy(), row.loc[contacts["j"]].to_numpy()
    out = []
    frames = contacts["t"].nunique()
    for k in range(int(row.max())):
        # (fx, fy) is the force of j on i: upward on the upper grain
        up = np.where((ri > k) & (rj <= k), contacts["fy"], 0.0) \
            + np.where((rj > k) & (ri <= k), -contacts["fy"], 0.0)
        out.append(dict(plane=k, force=float(up.sum() / frames),
                        grains_above=int((row > k).sum())))
    return pd.DataFrame(out)


def pair_forces(contacts: pd.DataFrame) -> pd.Series:
    """Time-averaged normal force of each contact, keyed (min id, max id)."""
    key = list(zip(np.minimum(contacts["i"], contacts["j"]), np.maximum(contacts["i"],
                                                                        contacts["j"])))
    frames = contacts["t"].nunique()
    return contacts.assign(key=key).groupby("key")["fn"].sum() / frames


def rest_bound(frames: pd.DataFrame, scene: Scene, span: float) -> float:
    """2 v / (g' T): how far the time-averaged load of grains all slower than v over T
    may be from their weight, relative to it."""
    loose = frames[~frames["fixed"]]
    v = float(np.hypot(loose["vx"], loose["vy"]).max())
    return 2.0 * v * scene.mass / (scene.weight * span)


def distribution(forces: pd.Series) -> dict:
    q = forces.quantile(list(QUANTILES))
    return dict(count=int(forces.size), mean=float(forces.mean()), std=float(forces.std()),
                max=float(forces.max()), **{f"q{int(100 * k)}": float(v) for k, v in q.items()})


# -- the suite ----------------------------------------------------------------------------
def run(ctx, cases=None):
    packing = packing_scene(ctx.quick, ctx.base)
    step_gap(ctx, packing)
    settled = ctx.run([Job("settle", packing, NATIVE)])["settle", NATIVE]
    if not settled.finished:
        ctx.gap("contact_forces", "the shared packing", f"the native packing {settled.status}: "
                f"{settled.error}")
        return
    frames = settled.result.frames
    frame = frames[frames["t"] == frames["t"].max()]
    planned_scenes = {n: s for n, s in relax_scenes(packing, frame, ctx.quick, ctx.base).items()
            if not cases or n in cases or "settle" in cases}
    outcomes = ctx.run([j for n, s in planned_scenes.items() for j in ctx.jobs(n, s)])
    tables = dict(planes=[], distribution=[], pairs=[], grains=[])
    forces = {}
    for name, scene in planned_scenes.items():
        relax = scene.time.duration
        done = {code: window(o.result, relax) for code, o in ctx.finished(outcomes, name)}
        if NATIVE not in done:
            continue
        row = rows_of(frame, scene.particles.diameter)
        span = 0.5 * relax
        for code, (f, c) in done.items():
            common = dict(test=name, code=code, scene=scene)
            bound = rest_bound(f, scene, span)
            planes = plane_forces(c, row)
            for p in planes.itertuples():
                weight = p.grains_above * scene.weight
                ctx.compare("contact_forces.load", quantity="force through the plane / "
                            "weight above" if p.plane else "load on the fixed row / "
                            "submerged weight", case=f"plane {p.plane}", value=p.force / weight,
                            reference=1.0, reference_kind="statics", scale=bound, **common)
                tables["planes"].append(dict(scene=name, code=code, plane=p.plane,
                                             force=p.force, weight_above=weight,
                                             bound=bound))
            forces[name, code] = pair_forces(c)
            tables["distribution"].append(dict(scene=name, code=code,
                                               **distribution(forces[name, code])))
        _compare_pairs(ctx, name, scene, forces, done, tables)
    for key, rows in tables.items():
        ctx.table(key, pd.DataFrame(rows))
    figures.contact_forces(ctx, planned_scenes, forces, pd.DataFrame(tables["planes"]))


def _compare_pairs(ctx, name, scene, forces, done, tables):
    """Distribution, pair-by-pair forces and per-grain counts of the shared contacts,
    against the native model. The forces are reported, not judged: which forces a
    hyperstatic bed relaxes into depends on how each code's incremental shear spring
    follows a contact, and no row of the equivalence table describes that (the gap says
    by how much they differ)."""
    codes = [c for c in ctx.codes if (name, c) in forces]
    shared = set.intersection(*(set(forces[name, c].index) for c in codes))
    ref = forces[name, NATIVE]
    ref_dist = distribution(ref)
    keys = sorted(shared)
    native_frames = done[NATIVE][0]
    y = native_frames[native_frames["t"] == native_frames["t"].max()].set_index("id")["y"]
    weak = sum(abs(y[i] - y[j]) < ROW_SPLIT * scene.particles.diameter for i, j in ref.index)
    for code in codes:
        f = forces[name, code]
        for key in keys:
            tables["pairs"].append(dict(scene=name, code=code, i=key[0], j=key[1],
                                        fn=float(f[key]), fn_native=float(ref[key])))
        counts = _per_grain(f.index)
        for grain, n in counts.items():
            tables["grains"].append(dict(scene=name, code=code, grain=grain, contacts=n))
        if code == NATIVE:
            continue
        common = dict(test=name, code=code, scene=scene)
        dist = distribution(f)
        for stat in ("mean", "std", *(f"q{int(100 * k)}" for k in QUANTILES), "max"):
            ctx.report(quantity=f"normal force {stat}", case="all contacts", value=dist[stat],
                       reference=ref_dist[stat], unit="N", note=HYPERSTATIC, **common)
        worst = float(max(abs(f[k] - ref[k]) for k in keys) / ref_dist["mean"])
        ctx.report(quantity="shared contacts: max |fn - fn_native| / mean fn",
                   case=f"{len(keys)} contacts", value=worst, reference=0.0,
                   note=HYPERSTATIC, **common)
        ctx.compare("contact_forces.contacts", quantity="contacts not shared with native",
                    case="all contacts", value=len(set(f.index) ^ set(ref.index)),
                    reference=0.0, reference_kind=NATIVE,
                    case_bounds={"tangential_spring": weak}, weak_contacts=weak, **common)
        native_counts = _per_grain(ref.index)
        differ = sum(counts.get(g, 0) != n for g, n in native_counts.items()) + \
            sum(g not in native_counts for g in counts)
        ctx.compare("contact_forces.contacts", quantity="grains whose contact count differs",
                    case="all grains", value=differ, reference=0.0, reference_kind=NATIVE,
                    case_bounds={"tangential_spring": 2 * weak}, weak_contacts=weak, **common)


HYPERSTATIC = ("hyperstatic: the forces depend on the relax path through each code's "
               "incremental shear spring")


def _per_grain(keys) -> dict:
    counts: dict = {}
    for i, j in keys:
        counts[i] = counts.get(i, 0) + 1
        counts[j] = counts.get(j, 0) + 1
    return counts
