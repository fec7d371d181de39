"""Suite 4, sheared flow: one paper case (tau* = 1.5) in every code, from the same
lattice, seed and forcing statistics, analysed by the one shared analysis
(bedload.analysis) and compared bin by bin with the combined statistical errors
(bedload.analysis.compare).

The run is chaotic: codes agree when their q* and profiles are statistically
indistinguishable (|z| <= 3 for q*, chi2/ndof of a profile within three standard
deviations of the chi2 distribution of its ndof, 1 + 3 sqrt(2/ndof)) once the bounds of
the rows of the equivalence table that are not exact (row_bounds) are allowed for: a
difference beyond both fails. Run for the engine-equivalent law (the three
codes integrate one law) and, in the full configuration, for the model's (the engines
then follow it only where their table says exact), with a native run of the model
without its caps beside it: how often each cap binds, and what the caps do to q*.

The engines' collision profile comes from their contact output (starts between frames,
a lower bound: bedload.analysis.collisions), the native model's from its impact count;
the two are shown, not judged.

The case is the setup's (bedload.crosscheck.setup): the paper's CASE at DT, or a user
scene with its own flow (tau* or u*), bed (its layers up to the configuration's) and
time step. A scene without a flow (no fluid, still water), with explicit bodies or
without gravity (a bed that does not pack) has none to shear: the suite is skipped for
it (skip).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..analysis.compare import compare_profiles, compare_scalars, summarize
from ..analysis.pipeline import analyze
from ..data import scene_path
from ..engines import NATIVE, liggghts
from ..scene import Scene, load_scene
from . import figures
from .impact_theory import oscillator
from .setup import layers, step, step_gap, within_limits
from .variants import variant

NUMBER = 4
NAME = "sheared"
TITLE = "Sheared flow (the setup's flow in every code, compared bin by bin)"

CASE = "paper_tau1.50"
DT = 2e-6  # s: within every code's limit for the paper bed (bedload check: 3.65e-6 s)
FULL = dict(layers=14, packing=0.3, duration=3.0, t_from=1.0,
            variants=("engine-equivalent", "model"))
QUICK = dict(layers=6, packing=0.15, duration=0.3, t_from=0.1,
             variants=("engine-equivalent",))
NO_CAPS = {"contact.en_max": math.inf, "contact.es_max": math.inf}
PROFILES = ("number_density", "up_over_ustar", "fdx_mean", "fdy_mean", "fdx_std")
TRANSPORT = (("q_star", "q* (flux)"), ("q_star_crossings", "q* (seam crossings)"))
# d ln q* / d ln (friction) taken as at most 1: q* changes at most in proportion to a
# change of the friction law. Far above the threshold q* depends on the friction through
# the threshold alone, and Meyer-Peter & Mueller's law gives 1.5 tau_c / (tau* - tau_c)
# = 0.05 at tau* = 1.5, so 1 is a conservative bound.
FRICTION_ELASTICITY = 1.0


def case_scene(quick: bool, base: Scene | None = None):
    """The setup's sheared bed: the paper's CASE, or the scene, in the configuration's
    durations (its layers at most the configuration's)."""
    cfg = QUICK if quick else FULL
    case = load_scene(scene_path(CASE)) if base is None else base
    return within_limits(case.replace(**{
        "bed.layers": layers(base, cfg["layers"]), "time.dt": step(base, DT),
        "time.packing": cfg["packing"], "time.duration": cfg["duration"],
        "output.contacts": True, "output.collisions": True}), base)


def skip(base: Scene) -> str:
    """Why the scene has no sheared flow to test ("" where it has)."""
    if not base.fluid_on:
        return "the scene has no fluid (fluid.enabled = false): no flow shears its bed"
    if not base.flow_on:
        return "the scene's fluid is still water (u* = 0): no flow shears its bed"
    if base.explicit:
        return "the scene places its grains as explicit bodies: the suite packs and " \
               "shears a bed"
    if base.run.gravity == 0:
        return "the scene has no gravity (run.gravity = 0): its bed does not pack"
    return ""


def flow(scene: Scene) -> str:
    """The case's flow, as the records name it: tau* (from u* where that sets it)."""
    fl = scene.fluid
    if fl.shear_velocity == 0:
        return f"tau* = {fl.shields:g}"
    g_d = (scene.specific_gravity - 1.0) * scene.run.gravity * scene.particles.diameter
    return f"tau* = {fl.shear_velocity ** 2 / g_d:.3g}" if g_d > 0 else \
        f"u* = {fl.shear_velocity:g} m/s"


NATIVE_ONLY = ("model-no-caps", "engine-equivalent-disk")
# the caps' binding in the sheared table: column -> field of the run's cap record
CAP_SHARES = {"cap_n_binding": "held_n_fraction", "cap_s_binding": "held_s_fraction",
              "capped_contacts": "capped_contact_fraction"}


def scenes(quick: bool, base: Scene | None = None) -> dict:
    """{name: scene}: each law, and for the native model alone the runs that measure the
    bounds of rows (sheared.q_star.bounds): the engine-equivalent law with the disk's
    inertia (row inertia) and (full) the model without caps (spring_caps, no_tension)."""
    case = case_scene(quick, base)
    out = {v: variant(case, v) for v in (QUICK if quick else FULL)["variants"]}
    out["engine-equivalent-disk"] = variant(case, "engine-equivalent").replace(
        **{"particles.inertia": "disk"})
    if "model" in out:
        out["model-no-caps"] = case.replace(**NO_CAPS)
    return out


def cases(quick: bool = False, base: Scene | None = None) -> list[str]:
    return list(scenes(quick, base))


def run(ctx, names):
    cfg = QUICK if ctx.quick else FULL
    planned_scenes = {n: s for n, s in scenes(ctx.quick, ctx.base).items()
            if names is None or n in names}
    step_gap(ctx, case_scene(ctx.quick, ctx.base))
    jobs = []
    for name, scene in planned_scenes.items():
        jobs += ctx.jobs(name, scene, codes=(NATIVE,) if name in NATIVE_ONLY else None)
    outcomes = ctx.run(jobs)
    analyses, binding, bins, fractions, rows = {}, {}, {}, {}, []
    for name, scene in planned_scenes.items():
        for code, o in ctx.finished(outcomes, name):
            a = analyses[name, code] = analyze(o.result, t_from=cfg["t_from"])
            binding[name, code] = cap_binding(o.result)
            t = a.transport
            rows.append(dict(scene=name, code=code, q_star=t["q_star"],
                             q_star_err=t["q_star_err"], q_star_crossings=t["q_star_crossings"],
                             q_star_crossings_err=t["q_star_crossings_err"],
                             t_from=t["t_from"], t_to=t["t_to"], block_s=t["block_s"],
                             collisions=a.collision_method, **binding[name, code]))
    for name, scene in planned_scenes.items():  # once every law has run: some bounds are measured
        ref = analyses.get((name, NATIVE))
        for code in ctx.engines if ref is not None else ():
            if (name, code) in analyses:  # each engine's profiles bin by bin, once
                own = row_bounds(ctx, code, scene, name, analyses)
                if own is None:
                    continue
                fractions[name, code] = own
                bins[name, code] = compare_profiles(analyses[name, code].profiles,
                                                    ref.profiles, list(PROFILES),
                                                    relative=sum(own.values()))
        _compare(ctx, name, scene, analyses, bins, fractions)
    _caps(ctx, planned_scenes, analyses, binding)
    ctx.table("sheared", pd.DataFrame(rows))
    ctx.table("sheared_profiles", pd.DataFrame(
        [dict(scene=n, code=c, **r) for (n, c), b in bins.items() for r in b.to_dict("records")]))
    figures.sheared(ctx, analyses)


def cap_binding(result) -> dict:
    """How often the caps bind in the sheared run, from the native kernel's cap tally
    (every contact step counted, kernel.TALLY): the shares of contact steps in which a
    cap holds e_n and e_s, and of contacts that ever reach a cap. NaN for the engines,
    whose springs have no caps, and for a scene without caps."""
    caps = result.meta.get("stages", {}).get("sheared", {}).get("caps") or {}
    return {key: math.nan if caps.get(field) is None else float(caps[field])
            for key, field in CAP_SHARES.items()}


def scene_bounds(scene) -> dict:
    """{row: the fraction of q* the row may change} for the rows whose bound follows from
    the scene alone (the reasons are those of sheared.q_star.bounds in the tolerances);
    the bounds of spring_caps, no_tension and inertia are measured (row_bounds)."""
    omega, zeta, _ = oscillator(scene.contact.kn, scene.contact.eta_n, 0.5 * scene.mass)
    return {"slip_rule": FRICTION_ELASTICITY * 2.0 * zeta,
            "tangential_spring": FRICTION_ELASTICITY * omega * scene.time.dt / math.pi,
            "log_law_flow": 2.0 * liggghts.RTOL}


def row_bounds(ctx, code: str, scene, name: str, analyses: dict) -> dict | None:
    """{row: the fraction of q* (and of each profile bin) the row may change} for the rows
    of the engine's table that are not exact for the scene (the reasons are those of
    sheared.q_star.bounds in the tolerances). None, with a gap recorded, where a bound is
    measured from native runs of the other laws and they did not run."""
    table = ctx.equivalence(code, scene)
    open_ = {r for r, row in table.items() if row["treatment"] not in ("exact", "unused")}
    out = scene_bounds(scene)
    # measured: the change of q* between native runs of two laws. The model's law differs
    # from the engines' in the no-tension rule and the inertia together; LIGGGHTS' spin
    # inertia with the engine-equivalent law ((sigma + C_M rho) pi d^5 / 60) lies between
    # the sphere's and the disk's, so (q* being monotonic in it) the disk bounds it
    model = name == "model"
    measured = {"spring_caps": ("model", "model-no-caps"),
                "no_tension": ("model-no-caps", "engine-equivalent"),
                "inertia": ("engine-equivalent-disk", "engine-equivalent")}
    if model:
        out["inertia"] = 0.0  # measured with no_tension
    for row, (a, b) in measured.items():
        if row not in open_ or row in out:
            continue
        if (a, NATIVE) not in analyses or (b, NATIVE) not in analyses:
            ctx.gap(name, f"{code}: bound of row {row}", f"the native runs '{a}' and '{b}' "
                    f"that measure it did not both run")
            return None
        ta, tb = analyses[a, NATIVE].transport, analyses[b, NATIVE].transport
        z = compare_scalars(ta["q_star"], ta["q_star_err"], tb["q_star"], tb["q_star_err"])
        out[row] = (abs(z["diff"]) + 2.0 * z["err"]) / abs(tb["q_star"])
    return {r: v for r, v in out.items() if r in open_}


def chi2_bound(ndof: int) -> float:
    """chi2/ndof three standard deviations above its mean for ndof degrees of freedom."""
    return 1.0 + 3.0 * math.sqrt(2.0 / ndof)


def _compare(ctx, name, scene, analyses, bins, row_fractions):
    for code in ctx.codes:  # each code's q* by its two measures (bedload.analysis.transport)
        a = analyses.get((name, code))
        if a is not None:
            t = a.transport
            z = compare_scalars(t["q_star_crossings"], t["q_star_crossings_err"],
                                t["q_star"], t["q_star_err"])
            ctx.compare("sheared.q_star", test=name, case=flow(scene), code=code,
                        scene=scene, quantity="q* by the seam crossings against the flux",
                        value=t["q_star_crossings"], reference=t["q_star"], norm=z["err"],
                        reference_kind="same run", law="own")
    ref = analyses.get((name, NATIVE))
    if ref is None:
        return
    for code in ctx.engines:
        a = analyses.get((name, code))
        if a is None or (name, code) not in bins:
            continue
        common = dict(test=name, case=flow(scene), code=code, scene=scene,
                      reference_kind=NATIVE)
        fractions = row_fractions[name, code]
        for key, label in TRANSPORT:
            z = compare_scalars(a.transport[key], a.transport[f"{key}_err"],
                                ref.transport[key], ref.transport[f"{key}_err"])
            ctx.compare("sheared.q_star", quantity=label, value=a.transport[key],
                        reference=ref.transport[key], norm=z["err"],
                        case_bounds={r: f * abs(ref.transport[key]) / z["err"]
                                     for r, f in fractions.items()}, **common)
        summary = summarize(bins[name, code])
        for row in summary.itertuples():
            if not row.ndof:
                continue
            ctx.compare("sheared.profile", quantity=f"{row.quantity}(y): chi2/ndof over "
                        f"{row.ndof} bins (max |z| {row.max_abs_z:.2g} at y/d = "
                        f"{row.y_max_z:g})", value=row.chi2_ndof,
                        case_bounds=dict.fromkeys(fractions, 0.0),
                        note="the rows' bounds are in the bins' errors: "
                        + ", ".join(f"{r} {f:.3g}" for r, f in fractions.items()),
                        **dict(common, reference=chi2_bound(row.ndof),
                               reference_kind="chi2 bound"))
        ctx.report(quantity="collision frequency at its peak (1/s): native impacts, "
                   f"{code} from its contact output ({a.collision_method})",
                   value=float(np.nanmax(a.profiles["collision_frequency"])),
                   reference=float(np.nanmax(ref.profiles["collision_frequency"])),
                   **{k: v for k, v in common.items()
                                               if k != "reference_kind"})


def _caps(ctx, planned_scenes, analyses, binding):
    """The native model's caps: how often each binds, and q* with and without them."""
    if "model" not in planned_scenes or ("model", NATIVE) not in analyses:
        return
    scene = planned_scenes["model"]
    with_caps = analyses["model", NATIVE].transport
    common = dict(test="model", case=flow(scene), code=NATIVE, scene=scene)
    for key, what in (("cap_n_binding", "contact steps held at the normal cap (en_max)"),
                      ("cap_s_binding", "contact steps held at the tangential cap (es_max)"),
                      ("capped_contacts", "contacts that reach a cap")):
        ctx.report(quantity=f"share of {what}", value=binding["model", NATIVE][key],
                   **common)
    if ("model-no-caps", NATIVE) in analyses:
        without = analyses["model-no-caps", NATIVE].transport
        z = compare_scalars(with_caps["q_star"], with_caps["q_star_err"],
                            without["q_star"], without["q_star_err"])
        ctx.report(quantity=f"q* with the caps against without them (z = {z['z']:.2g})",
                   value=with_caps["q_star"], reference=without["q_star"],
                   reference_kind="native without caps", **common)
