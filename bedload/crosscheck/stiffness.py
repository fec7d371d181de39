"""Suite 5, stiffness and time step: what each code does with a stiff spring or a long
step, beside what `bedload check` (bedload.stability.verdict) predicts for the scene.

The map: a small dry bed (3 columns, 3 layers, a fixed row; the engine-equivalent law,
so that every code integrates the law the check assumes) packed under gravity with kn
from 1e5 to 1e9 N/m and dt as fractions and multiples of the check's critical step.
eta_n (and eta_s, in Table 1's ratio) give every cell the pair damping ratio MAP_ZETA, so
the cells differ only in stiffness and step, and a bed whose step is sound comes to rest
within the packing on any path: at Table 1's damping ratio (0.007, e = 0.98) a grain left
hopping on the surface can keep a bed from rest for longer, which says nothing about the
step.
Beside it, the paper's own cases: its
printed dt = 2e-5 s forced on the paper bed, kn 100 times Table 1's, and sheared beds up
to tau* = 5.

Each run is classified
    blew-up     it stopped: BlowUpError (native, or an engine whose state went
                non-finite) or EngineError (an engine crashed, or ran past its time
                limit); or it finished with a speed or an overlap past the native model's
                blow-up bounds (bedload.native.run.NativeModel.bounds: an engine keeps
                stepping a diverged state as long as it stays finite);
    inaccurate  it finished, but a settling bed is not at rest at the end (a loose grain
                faster than REST_SPEED), or a contact overlapped deeper than the energy
                bound of the fastest approach allows (the step did not resolve it);
    stable      otherwise.
A cell agrees with the check when stable is predicted stable, or blew-up / inaccurate
predicted unstable; "conservative" where the check refused a step the run survived;
"unsafe" (a failure) where the check passed a step the run did not survive.
"""

from __future__ import annotations

import math

import pandas as pd

from ..constants import REST_SPEED
from ..data import scene_path
from ..scene import Scene, load_scene
from ..stability import verdict
from . import figures
from .variants import engine_equivalent

NUMBER = 5
NAME = "stiffness"
TITLE = "Stiffness and time step (kn x dt map, the paper's dt forced, kn 100 x, tau* to 5)"

MAP_ZETA = 0.1  # damping ratio of a pair in the map's cells (e = 0.73)
KN_FULL = (1e5, 1e6, 1e7, 1e8, 1e9)
KN_QUICK = (1e5, 1e7)
FRACTIONS_FULL = (0.5, 0.9, 1.1, 2.0)  # dt / dt_crit
FRACTIONS_QUICK = (0.5, 2.0)
SHIELDS_FULL = (1.5, 3.0, 5.0)
SHIELDS_QUICK = (5.0,)
PACKING = 0.12  # s: the small bed is at rest by ~0.08 s at a stable step
QUIET = 0.02  # s at rest after it
SHEARED = dict(full=0.05, quick=0.02)  # s of sheared flow of the tau* cells
EVERY = 1e-3
# s: the engines' slowest costs measured here (YADE, the 11-grain bed: ~45 us a step;
# with a fluid ~4 us a particle-step; start-up ~1 s), for the time limit of unstable runs
ENGINE_STEP_S = 5e-5
ENGINE_UPDATE_S = 4e-6
ENGINE_START_S = 2.0


def small_bed(**changes) -> Scene:
    return Scene().replace(**{"bed.columns": 3, "bed.layers": 3, "time.packing": PACKING,
                              "time.duration": QUIET, "output.every": EVERY,
                              "output.contacts": True, **changes})


def map_scene(kn: float, fraction: float) -> Scene:
    """The map's cell: the dry small bed with the engine-equivalent law, kn (ks in Table
    1's ratio), the pair damping ratio MAP_ZETA, dt = fraction x the check's dt_crit."""
    t1 = Scene().contact
    dry = small_bed(**{"fluid.enabled": False, "turbulence.enabled": False})
    eta_n = 2.0 * MAP_ZETA * math.sqrt(0.5 * dry.mass * kn)
    base = engine_equivalent(dry.replace(**{
        "contact.kn": kn, "contact.ks": kn * t1.ks / t1.kn, "contact.eta_n": eta_n,
        "contact.eta_s": eta_n * t1.eta_s / t1.eta_n}))
    dt_crit = float(verdict(base)[1]["dt_crit"])
    return base.replace(**{"time.dt": fraction * dt_crit})


def extreme_scenes(quick: bool) -> dict:
    """{name: (scene, settles)}: the paper's cases."""
    out = {}
    paper_dt = load_scene(scene_path("paper_table1_dt")).replace(**{"time.duration": 0.01})
    out["paper-dt-2e-5"] = (paper_dt, True)
    t1 = Scene().contact
    stiff = small_bed(**{"fluid.shields": 0.0, "turbulence.enabled": False,
                         "contact.kn": 100 * t1.kn, "contact.ks": 100 * t1.ks})
    out["kn-100x-dt-1e-6"] = (stiff.replace(**{"time.dt": 1e-6}), True)
    if not quick:
        dt_crit = float(verdict(stiff)[1]["dt_crit"])
        out["kn-100x-dt-0.5crit"] = (stiff.replace(**{"time.dt": 0.5 * dt_crit}), True)
    for tau in (SHIELDS_QUICK if quick else SHIELDS_FULL):
        out[f"tau{tau:g}"] = (small_bed(**{"fluid.shields": tau, "time.dt": 2e-6,
                                           "time.duration": SHEARED["quick" if quick
                                                                    else "full"]}), False)
    return out


def scenes(quick: bool) -> dict:
    """{name: (scene, settles, kn, fraction)}."""
    out = {}
    for kn in (KN_QUICK if quick else KN_FULL):
        for fraction in (FRACTIONS_QUICK if quick else FRACTIONS_FULL):
            out[f"kn{kn:.0e}-dt{fraction:g}crit"] = (map_scene(kn, fraction), True, kn,
                                                    fraction)
    for name, (scene, settles) in extreme_scenes(quick).items():
        out[name] = (scene, settles, scene.contact.kn, None)
    return out


def cases(quick: bool = False) -> list[str]:
    return list(scenes(quick))


# -- classification ---------------------------------------------------------------------
def overlap_bound(scene: Scene, v_max: float) -> float:
    """Deepest overlap a resolved contact can reach: two grains approaching at up to
    2 v_max (m* <= m) store at most 1/2 m (2 v_max)^2 = 1/2 kn delta^2, on top of a
    static load no larger than the weight of every loose grain."""
    kn = scene.contact.kn
    return 2.0 * v_max * math.sqrt(scene.mass / kn) + scene.n_loose * scene.weight / kn


def blow_up_bounds(scene: Scene) -> tuple[float, float]:
    """(deepest overlap, top speed) past which the native model stops a run."""
    from ..native.run import NativeModel
    bounds = NativeModel(scene).bounds
    return bounds.overlap, math.sqrt(bounds.speed2)


def classify(status: str, error: str, result, scene: Scene,
             settles: bool) -> tuple[str, str, dict]:
    """(observed, reason, measured values) of one run (see the module's docstring)."""
    if status in ("blown-up", "failed"):
        return "blew-up", f"{status}: {error}", {}
    if status != "finished":
        return "not-run", f"{status}: {error}", {}
    energy, contacts = result.energy, result.contacts
    v_max = float(energy["vmax"].max())
    deepest = float(contacts["overlap"].max()) if len(contacts) else 0.0
    bound = overlap_bound(scene, v_max)
    values = dict(v_max=v_max, overlap_max=deepest, overlap_bound=bound)
    overlap_limit, speed_limit = blow_up_bounds(scene)
    if v_max > speed_limit or deepest > overlap_limit:
        return "blew-up", f"finished past the blow-up bounds: {v_max:.3g} m/s, overlap " \
                          f"{deepest:.3g} m", values
    if settles:
        v_end = float(energy.loc[energy["t"] >= 0.0, "vmax"].max())
        values["v_quiet"] = v_end
        if not v_end < REST_SPEED:
            return "inaccurate", f"not at rest: {v_end:.3g} m/s after settling", values
    if deepest > bound:
        return "inaccurate", f"overlap {deepest:.3g} m beyond the energy bound " \
                             f"{bound:.3g} m", values
    return "stable", "", values


def agreement(predicted_stable: bool, observed: str) -> str:
    if observed == "not-run":
        return "not-run"
    if predicted_stable:
        return "agree" if observed == "stable" else "unsafe"
    return "conservative" if observed == "stable" else "agree"


def time_limit(scene: Scene) -> float | None:
    """An engine's time limit for a step the check calls unstable: an engine slowed down
    by a diverged state (YADE's collider on grains at 1e4 m/s) is stopped at three times
    what the run would cost, from its steps and grains at the engines' slowest measured
    costs (ENGINE_STEP_S a step, ENGINE_UPDATE_S a particle-step, ENGINE_START_S to start)."""
    if verdict(scene)[0]:
        return None
    steps = (scene.time.packing + scene.time.duration) / scene.time.dt
    return 3.0 * (ENGINE_START_S + steps * (ENGINE_STEP_S + ENGINE_UPDATE_S * scene.n_particles))


def run(ctx, cases=None):
    plan = {n: v for n, v in scenes(ctx.quick).items() if not cases or n in cases}
    outcomes = ctx.run([j for n, (s, *_) in plan.items()
                        for j in ctx.jobs(n, s, force=True, timeout=time_limit(s))])
    for name, (scene, settles, kn, fraction) in plan.items():
        ok, worst = verdict(scene)
        for code in ctx.codes:
            o = outcomes[name, code]
            observed, reason, values = classify(o.status, o.error, o.result, scene, settles)
            agree = agreement(ok, observed)
            ctx.cell(case=name, code=code, kn=kn, dt=scene.time.dt,
                     dt_crit=float(worst["dt_crit"]), dt_over_crit=scene.time.dt /
                     float(worst["dt_crit"]), limiting_mode=str(worst["kind"]),
                     fraction=fraction, predicted="stable" if ok else "unstable",
                     observed=observed, reason=reason, agreement=agree,
                     status="fail" if agree == "unsafe" else "pass", wall_s=o.wall_s,
                     **values)
    cells = pd.DataFrame([c for c in ctx.cells if c["suite"] == NAME])
    ctx.table("cells", cells)
    figures.stiffness(ctx, cells)
