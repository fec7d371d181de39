"""Suite 6, fluid forcing: single grains with no contact, so every code integrates the
same deterministic path and nothing chaotic hides a difference.

* settling: a grain released from rest in still water. Its velocity follows the closed
  form of m dv/dt = W' - A v^2 - B v (submerged weight W', drag eqs. 1 and 4 with
  A = 1/2 rho A2 d^2 C_Dinf, B = 1/2 rho A2 d^2 24 nu / d, m with the added mass), which
  with the roots r1 = w_t > 0 > r2 of A v^2 + B v - W' is
  v(t) = (r1 - q r2) / (1 - q), q = (r1 / r2) exp(-A (r1 - r2) t / m):
  judged at the last frame, where the velocity has reached w_t (the step leaves the fixed
  point W' = A w_t^2 + B w_t exact);
* carried: a grain released at rest in the log-law flow with no gravity, so it
  accelerates towards the flow its frontal disk sees, U_e(y) (bedload.flow.disk_average):
  the slip w = U_e - u obeys m dw/dt = -A w^2 - B w, so
  w(t) = B w0 / ((A w0 + B) exp(B t / m) - A w0) with w0 = U_e; it crosses the periodic
  seam many times, and its wrapped position is compared with the native model's: a code
  with another periodic width puts it elsewhere;
* turbulent: the same in the turbulent flow. Every code draws the same normals (the
  native counter-based generator), so the velocity history is the native one to the
  step's round-off; a code without the turbulence, or with other draws, leaves it by
  about the turbulence's intensity, s_u ~ 2 u*.

The grain and the fluid are the setup's (bedload.crosscheck.setup): Table 1's, or a user
scene's (its diameter, density, fluid, drag, turbulence and gravity), the heights and
the width in its diameters, the step DT scaled by the drag's relaxation time (so that
lambda dt stays Table 1's), the flow of the carried grains the suite's own U_STAR. A
scene without fluid has nothing to force its grains (skip); without gravity it has no
settling case, without turbulence no turbulent one (gaps).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import closed_forms
from ..engines import NATIVE
from ..flow import disk_average, log_law
from ..scene import Scene
from . import figures
from .setup import TABLE1, bodies, physics

NUMBER = 6
NAME = "forcing"
TITLE = "Fluid forcing of free grains (settling, carried, turbulent: closed forms and paths)"

DT = 1e-5  # s: no contact, so the step only has to resolve the drag's relaxation time
FULL = dict(duration=0.5)
QUICK = dict(duration=0.3)
Y0 = 2.0  # d above the flow origin: a grain clear of the bed's roughness
U_STAR = 0.05  # m/s, the carried and turbulent grains' shear velocity (tau* ~ 0.03 ... 1.5)


def relaxation_rate(scene: Scene) -> float:
    """lambda = (2 a w + b) / m, the rate at which the drag relaxes a grain's slip at its
    settling velocity w (w = 0 without gravity)."""
    a, b = closed_forms.drag_coefficients(scene)
    w = closed_forms.terminal_velocity(a, b, scene.weight) if a > 0 and scene.weight > 0 \
        else (scene.weight / b if b > 0 else 0.0)
    return (2.0 * a * w + b) / scene.mass


def forcing_dt(base: Scene | None) -> float:
    """DT for Table 1's grain; for a scene's, the step with Table 1's lambda dt."""
    return DT * (relaxation_rate(TABLE1) / relaxation_rate(physics(base)))


def _scene(duration: float, base: Scene | None = None, **keys) -> Scene:
    d = physics(base).particles.diameter
    return bodies(base, [dict(x=2 * d, y=Y0 * d)], **{
        "domain.width": 4 * d, "fluid.origin": 0.0, "turbulence.enabled": False,
        "time.dt": forcing_dt(base), "time.duration": duration, "output.every": 1e-3,
        "output.contacts": False, "output.collisions": False, **keys})


def skip(base: Scene) -> str:
    """Why the scene has no fluid forcing to test ("" where it has)."""
    if not base.fluid_on:
        return "the scene has no fluid (fluid.enabled = false): nothing forces its grains"
    if relaxation_rate(base) == 0:
        return "the scene's drag is zero (fluid.cd_inf = 0 and fluid.viscosity = 0)"
    return ""


def scenes(quick: bool, base: Scene | None = None) -> dict:
    """{name: scene} of the setup; a scene without gravity has no settling case, one
    without turbulence no turbulent one (missing: run records them as gaps)."""
    own = physics(base)
    duration = (QUICK if quick else FULL)["duration"]
    flow = {"fluid.shear_velocity": U_STAR, "fluid.shields": None, "run.gravity": 0.0}
    out = {}
    if own.run.gravity > 0:
        out["settling"] = _scene(duration, base, **{"fluid.shields": 0.0,
                                                    "fluid.shear_velocity": None})
    out["carried"] = _scene(duration, base, **flow)
    if own.turbulence.enabled:
        out["turbulent"] = _scene(duration, base, **flow, **{"turbulence.enabled": True})
    return out


MISSING = {"settling": "the scene has no gravity (run.gravity = 0): no grain settles",
           "turbulent": "the scene has no turbulence (turbulence.enabled = false)"}


def cases(quick: bool = False, base: Scene | None = None) -> list[str]:
    return list(scenes(quick, base))


def settling_velocity(scene: Scene, t: float) -> float:
    """The closed form of the velocity (downward positive) of a grain released from rest
    in still water, at time t (bedload.closed_forms)."""
    a, b = closed_forms.drag_coefficients(scene)
    return float(closed_forms.settling_velocity(t, scene.mass, a, b, scene.weight))


def carried_velocity(scene: Scene, y: float, t: float) -> float:
    """The closed form of the velocity of a grain released from rest at y in the mean
    flow, at time t: U_e (the log law averaged over its frontal disk) less the slip."""
    fl = scene.fluid
    ks = fl.ks_over_d * scene.particles.diameter
    profile = lambda z: log_law(np.minimum(z, fl.depth), scene.shear_velocity, ks)  # noqa: E731
    u_e = float(disk_average(profile, np.array([y]), 0.5 * scene.particles.diameter)[0])
    a, b = closed_forms.drag_coefficients(scene)
    return u_e - float(closed_forms.relaxed_slip(t, scene.mass, a, b, u_e))


def start(scene: Scene) -> float:
    """The height the grain starts at (above the flow origin)."""
    return scene.body[0].y


def run(ctx, cases=None):
    planned_scenes = {n: s for n, s in scenes(ctx.quick, ctx.base).items()
                      if not cases or n in cases}
    for name, why in MISSING.items():
        if name not in planned_scenes and not cases:
            ctx.gap(name, f"the {name} grain", why)
    outcomes = ctx.run([j for n, s in planned_scenes.items() for j in ctx.jobs(n, s)])
    rows, paths = [], {}
    for name, scene in planned_scenes.items():
        for code, o in ctx.finished(outcomes, name):
            f = o.result.frames
            paths[name, code] = f[f["t"] >= 0].sort_values("t").reset_index(drop=True)
            last = paths[name, code].iloc[-1]
            rows.append(dict(scene=name, code=code, t=last["t"], x=last["x"],
                             x_unwrapped=last["x_unwrapped"], vx=last["vx"], vy=last["vy"]))
        _compare(ctx, name, scene, paths)
    ctx.table("forcing", pd.DataFrame(rows))
    closed = {n: f for n, f in (
        ("settling", lambda t: settling_velocity(planned_scenes["settling"], t)),
        ("carried", lambda t: carried_velocity(planned_scenes["carried"],
                                               start(planned_scenes["carried"]), t)))
        if n in planned_scenes}
    figures.forcing(ctx, planned_scenes, paths, closed)


def _compare(ctx, name, scene, paths):
    for code in ctx.codes:
        p = paths.get((name, code))
        if p is None:
            continue
        last = p.iloc[-1]
        common = dict(test=name, case=f"t = {last['t']:g} s", code=code, scene=scene)
        if name == "settling":
            ctx.compare("forcing.terminal", quantity="settling velocity", value=-last["vy"],
                        reference=settling_velocity(scene, last["t"]), unit="m/s",
                        reference_kind="closed form", law="own", **common)
        elif name == "carried":
            ctx.compare("forcing.terminal", quantity="velocity carried by the flow",
                        value=last["vx"], reference=carried_velocity(scene, start(scene),
                                                                     last["t"]),
                        unit="m/s", reference_kind="closed form", law="own", **common)
        ref = paths.get((name, NATIVE))
        if code == NATIVE or ref is None or name == "settling":
            continue
        both = p.merge(ref, on="t", suffixes=("", "_ref"))
        travelled = float(ref["x_unwrapped"].iloc[-1] - ref["x_unwrapped"].iloc[0])
        ctx.compare("forcing.path", quantity="wrapped position against native",
                    value=float((both["x"] - both["x_ref"]).abs().max()) / travelled,
                    reference=0.0, reference_kind=NATIVE,
                    case_bounds={"integrator": 0.0}, **common)
        speed = np.hypot(both["vx"] - both["vx_ref"], both["vy"] - both["vy_ref"])
        # half a step of the acceleration at each frame, from the drag the step applied
        accel = np.hypot(both["fdx_ref"], both["fdy_ref"]) / scene.mass
        half_step = float(accel.max()) * scene.time.dt / 2.0 / scene.shear_velocity
        ctx.compare("forcing.path", quantity="velocity against native (max / u*)",
                    value=float(speed.max()) / scene.shear_velocity, reference=0.0,
                    reference_kind=NATIVE, case_bounds={"integrator": half_step}, **common)
