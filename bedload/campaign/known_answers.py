"""The verification cases with a known answer, as the work-precision stage runs them:
for each, a scene at a given time step and a measurement of its result against the
closed form (bedload.stability, bedload.closed_forms), in any code.

Every code is held to the closed form of the law it implements: the native model to
the scene's normal rule, an engine to its own (bedload.engines.normal_rule: its
equivalence row `no_tension`), each with its own rotational inertia (row `inertia`).
Each scene holds COPIES grains (or pairs) side by side that never meet: impacts that
touch at evenly spread fractions of a step (the error is the rms over where in a step
a contact starts), grains settling from a spread of start speeds, grains carried at a
spread of heights. One run measures the case broadly, and its wall time is that of
enough particle-steps to grow as 1/dt rather than a start-up cost alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..analysis.loads import load_on_fixed_row
from ..closed_forms import (drag_coefficients, gross_sliding, relaxed_slip,
                            settling_velocity, terminal_velocity)
from ..engines import inertia, normal_rule, velocity_shift
from ..engines.plan import plan
from ..flow import U_E, FlowTable
from ..scene import Scene
from ..stability import contact_duration, restitution

COPIES = 64  # grains or pairs per scene by default; impact k touches at (k + 1/2)/copies
N_FREE = 10  # steps of free flight before the touch
SPACING = 4.0  # d between the copies of an impact
V_IMPACT = 0.2  # m/s, speed of approach of the impacts
SLIDING_ANGLE = 60.0  # degrees between the approach and the line of centres
SLIDING_MU = 0.1  # friction of the sliding impact: gross sliding from ~25 degrees on
# Every code takes a start velocity as v(-dt/2) (the leapfrog's; LIGGGHTS' data file moves
# it to t = 0), and saves the velocity of t a part of a step after the leapfrog's
# v(t - dt/2) (bedload.engines.velocity_shift: equivalence row integrator). A frame at t
# therefore holds the exact solution that starts at the given velocity at 0, at
# t + velocity_shift(code) dt.


@dataclass(frozen=True)
class Case:
    """A known-answer case: scene(dt, copies) -> Scene; measure(result, scene, code) ->
    {quantity: (measured, exact, relative error)}; tolerance: the relative error each
    quantity must stay within at the finest dt, with where it comes from."""

    name: str
    setup: str  # what the scene holds, in words
    reference: str  # the closed form the error is taken against
    scene: Callable[[float], Scene]
    measure: Callable
    tolerance: dict  # quantity -> (tolerance, source)


def _base(bodies, **dotted) -> Scene:
    data = {"fluid": {"enabled": False}, "turbulence": {"enabled": False},
            "run": {"gravity": 0.0}, "body": bodies}
    for key, value in dotted.items():
        section, _, name = key.partition(".")
        data.setdefault(section, {})[name] = value
    return Scene.from_dict(data)


def _phase(k: int, copies: int) -> float:
    return (k + 0.5) / copies


def _impact_time(scene: Scene, m_star: float) -> float:
    c = scene.contact
    omega = math.sqrt(c.kn / m_star)
    zeta = c.eta_n / (2.0 * math.sqrt(m_star * c.kn))
    return contact_duration(omega, zeta, "paper")


# -- head-on impacts ------------------------------------------------------------------
def head_on_scene(target: str):
    """Head-on impacts along x at V_IMPACT: a free pair (each at half the speed) or a
    grain onto a fixed grain."""
    def scene(dt: float, copies: int = COPIES) -> Scene:
        probe = _base([dict(x=0.0, y=0.0)])
        d = probe.particles.diameter
        bodies = []
        for k in range(copies):
            x0, gap = k * SPACING * d, V_IMPACT * dt * (N_FREE + _phase(k, copies))
            if target == "fixed":
                bodies += [dict(x=x0, y=0.01, fixed=True),
                           dict(x=x0 + d + gap, y=0.01, vx=-V_IMPACT)]
            else:
                bodies += [dict(x=x0, y=0.01, vx=0.5 * V_IMPACT),
                           dict(x=x0 + d + gap, y=0.01, vx=-0.5 * V_IMPACT)]
        m_star = probe.mass if target == "fixed" else 0.5 * probe.mass
        duration = (N_FREE + 21) * dt + 1.5 * _impact_time(probe, m_star)
        return _base(bodies, **{"domain.width": copies * SPACING * d, "time.dt": dt,
                                "time.duration": duration, "output.every": duration})
    return scene


def head_on_measure(target: str):
    def measure(result, scene: Scene, code: str) -> dict:
        c, d, dt = scene.contact, scene.particles.diameter, scene.time.dt
        m_star = scene.mass if target == "fixed" else 0.5 * scene.mass
        omega = math.sqrt(c.kn / m_star)
        zeta = c.eta_n / (2.0 * math.sqrt(m_star * c.kn))
        rule = normal_rule(code, scene)
        e_exact, t_exact = restitution(zeta, rule), contact_duration(omega, zeta, rule)
        last = result.frame(result.frames["t"].max()).set_index("id")
        e, t_c = [], []
        copies = len(scene.body) // 2
        for k in range(copies):
            a, b = last.loc[2 * k], last.loc[2 * k + 1]
            v_sep = b["vx"] - a["vx"]
            gap_end = b["x_unwrapped"] - a["x_unwrapped"] - d
            # free flight is exact in every code: both flights extrapolated to zero gap
            t_part = last["t"].iloc[0] - gap_end / v_sep
            e.append(v_sep / V_IMPACT)
            t_c.append(t_part - dt * (N_FREE + _phase(k, copies)))
        return {f"restitution ({target})": _rms(e, e_exact),
                f"contact duration ({target})": _rms(t_c, t_exact)}
    return measure


def _rms(values, exact: float):
    """(mean measured, exact, rms relative error over the copies)."""
    values = np.asarray(values, dtype=float)
    return float(values.mean()), exact, float(np.sqrt(np.mean((values / exact - 1.0) ** 2)))


# -- oblique impact in gross sliding ---------------------------------------------------
def sliding_scene(dt: float, copies: int = COPIES) -> Scene:
    probe = _base([dict(x=0.0, y=0.0)])
    d = probe.particles.diameter
    n0, v0 = _sliding_geometry()
    bodies = []
    for k in range(copies):
        fixed = np.array([k * SPACING * d, 0.01])
        p0 = fixed + d * n0 - v0 * (N_FREE + _phase(k, copies)) * dt
        bodies += [dict(x=float(fixed[0]), y=float(fixed[1]), fixed=True),
                   dict(x=float(p0[0]), y=float(p0[1]), vx=float(v0[0]), vy=float(v0[1]))]
    duration = (N_FREE + 21) * dt + 1.5 * _impact_time(probe, probe.mass)
    return _base(bodies, **{"domain.width": copies * SPACING * d, "contact.mu": SLIDING_MU,
                            "time.dt": dt, "time.duration": duration,
                            "output.every": duration})


def _sliding_geometry():
    """Line of centres at touch (from the fixed grain to the grain) and the approach."""
    n0 = np.array([0.0, 1.0])
    angle = math.radians(SLIDING_ANGLE)
    v0 = V_IMPACT * (-math.cos(angle) * n0 + math.sin(angle) * np.array([1.0, 0.0]))
    return n0, v0


def sliding_measure(result, scene: Scene, code: str) -> dict:
    d, c = scene.particles.diameter, scene.contact
    n0, v0 = _sliding_geometry()
    zeta = c.eta_n / (2.0 * math.sqrt(scene.mass * c.kn))
    e_n = restitution(zeta, normal_rule(code, scene))
    k2 = inertia(code, scene) / (scene.mass * (0.5 * d) ** 2)
    last = result.frame(result.frames["t"].max()).set_index("id")
    e_t, spin, exact = [], [], None
    for k in range(len(scene.body) // 2):
        f, g = last.loc[2 * k], last.loc[2 * k + 1]
        centre = np.array([f["x_unwrapped"], f["y"]])
        p = np.array([g["x_unwrapped"], g["y"]]) - centre
        v = np.array([g["vx"], g["vy"]])
        # the line of centres at separation: back along the free flight to distance d
        back = (p @ v - math.sqrt((p @ v) ** 2 - (v @ v) * (p @ p - d * d))) / (v @ v)
        n_mid = n0 + (p - back * v) / d  # the impulse lies along the mid-contact normal
        n_mid /= np.linalg.norm(n_mid)
        t_mid = np.array([n_mid[1], -n_mid[0]])
        v_n, v_t = -(v0 @ n_mid), v0 @ t_mid
        exact = gross_sliding(e_n, c.mu, v_n, v_t, k2)
        e_t.append((v @ t_mid) / v_t)
        spin.append(abs(g["omega"]) * 0.5 * d)
    return {"tangential restitution e_t (gross sliding)": _rms(e_t, exact[0]),
            "rebound spin omega R (gross sliding)": _rms(spin, exact[1])}


# -- drag on a single grain -------------------------------------------------------------
SETTLING_DURATION = 0.3  # s: six relaxation times m / (2 a w) of the Table 1 grain
SETTLING_START = 2.0  # the start speeds span 0 to this many terminal speeds, downward
CARRIED_HEIGHTS = (0.75, 40.0)  # d above the flow origin: the heights span this range
CARRIED_U_STAR = 0.2  # m/s
CARRIED_VISCOSITY = 1.0e-3  # m2/s: a relaxation m / b of 4.4 ms
CARRIED_DURATION = 0.03  # s
FRAMES = 30  # saved frames over the run of a drag case
# lone grains never touch one another: their contact law only enters the check
LONE = {"contact.kn": 1.0, "contact.ks": 1.0, "contact.eta_n": 0.0, "contact.eta_s": 0.0}
ORIGIN = 0.01  # m, the flow origin of the carried grains


def _lone(bodies, dt, duration, **dotted) -> Scene:
    d = Scene().particles.diameter
    return _base(bodies, **LONE, **{
        "fluid.enabled": True, "domain.width": len(bodies) * SPACING * d, "time.dt": dt,
        "time.duration": duration, "output.every": max(dt, duration / FRAMES), **dotted})


def settling_starts(scene: Scene, copies: int) -> np.ndarray:
    a, b = drag_coefficients(scene)
    return np.linspace(0.0, SETTLING_START, copies) * terminal_velocity(a, b, scene.weight)


def settling_scene(dt: float, copies: int = COPIES) -> Scene:
    d = Scene().particles.diameter
    probe = _lone([dict(x=k * SPACING * d, y=0.5) for k in range(copies)], dt,
                  SETTLING_DURATION, **{"fluid.shields": 0.0, "run.gravity": 9.81})
    return probe.replace(body=[dict(x=b.x, y=b.y, vy=-float(v0)) for b, v0
                               in zip(probe.body, settling_starts(probe, copies))])


def settling_measure(result, scene: Scene, code: str) -> dict:
    a, b = drag_coefficients(scene)
    w = terminal_velocity(a, b, scene.weight)
    f = result.frames
    f = f[f["t"] > 0]
    v0 = settling_starts(scene, len(scene.body))[f["id"].to_numpy()]
    v = -f["vy"].to_numpy()
    v_exact = settling_velocity(f["t"].to_numpy() + velocity_shift(code) * scene.time.dt,
                                scene.mass, a, b, scene.weight, v0)
    worst = int(np.abs(v - v_exact).argmax())
    return {"settling velocity": (float(v[worst]), float(v_exact[worst]),
                                  float(np.abs(v - v_exact).max() / w))}


def carried_scene(dt: float, copies: int = COPIES) -> Scene:
    d = Scene().particles.diameter
    heights = np.geomspace(*CARRIED_HEIGHTS, copies) * d
    return _lone([dict(x=k * SPACING * d, y=ORIGIN + float(h)) for k, h in enumerate(heights)],
                 dt, CARRIED_DURATION, **{
                     "fluid.origin": ORIGIN, "fluid.shear_velocity": CARRIED_U_STAR,
                     "fluid.viscosity": CARRIED_VISCOSITY})


def carried_measure(result, scene: Scene, code: str) -> dict:
    a, b = drag_coefficients(scene)
    f = result.frames
    f = f[f["t"] > 0]
    # the flow each grain feels at its (fixed) elevation: the table every code is given
    u_flow = FlowTable(scene).at(f["y"].to_numpy())[:, U_E]
    t = f["t"].to_numpy() + velocity_shift(code) * scene.time.dt
    u_exact = u_flow - relaxed_slip(t, scene.mass, a, b, u_flow)
    error = np.abs(f["vx"].to_numpy() - u_exact) / u_flow
    worst = int(error.argmax())
    return {"carried velocity": (float(f["vx"].iloc[worst]), float(u_exact[worst]),
                                 float(error[worst]))}


# -- the packed bed on its fixed row ------------------------------------------------------
BED = {"fluid.shields": 0.0, "turbulence.enabled": False, "time.packing": 0.3,
       "time.duration": 0.007, "output.every": 7e-5, "output.contacts": True}


def bed_scene(dt: float, copies: int = COPIES) -> Scene:
    """The paper's bed (copies do not apply: it is one bed)."""
    return Scene().replace(**BED, **{"time.dt": dt})


def bed_measure(result, scene: Scene, code: str) -> dict:
    load = load_on_fixed_row(result)
    ratio = float(load[load.index >= 0].mean()) / (scene.n_loose * scene.weight)
    return {"fixed-row load / submerged weight": (ratio, 1.0, abs(ratio - 1.0))}


TESTS = "tests/verification"
IMPACT = "bedload.stability.restitution, contact_duration"
SLIDING_SOURCE = "docs/engines.md: the codes' tangential rebounds agree to 0.1 %"
CASES = {c.name: c for c in (
    Case("impact-pair", "normal impact of a free pair", IMPACT, head_on_scene("pair"),
         head_on_measure("pair"),
         {"restitution (pair)": (5e-3, f"{TESTS}/test_contact_physics.py"),
          "contact duration (pair)": (5e-3, f"{TESTS}/test_contact_physics.py")}),
    Case("impact-fixed", "normal impact onto a fixed grain", IMPACT, head_on_scene("fixed"),
         head_on_measure("fixed"),
         {"restitution (fixed)": (5e-3, f"{TESTS}/test_contact_physics.py"),
          "contact duration (fixed)": (5e-3, f"{TESTS}/test_contact_physics.py")}),
    Case("gross-sliding", f"oblique impact onto a fixed grain at {SLIDING_ANGLE:g} degrees, "
         f"mu = {SLIDING_MU:g}", "bedload.closed_forms.gross_sliding", sliding_scene,
         sliding_measure,
         {"tangential restitution e_t (gross sliding)": (1e-3, SLIDING_SOURCE),
          "rebound spin omega R (gross sliding)": (1e-3, SLIDING_SOURCE)}),
    Case("settling", f"settling in still water from 0 to {SETTLING_START:g} times the "
         "terminal speed", "bedload.closed_forms.settling_velocity", settling_scene,
         settling_measure,
         {"settling velocity": (2e-3, f"{TESTS}/test_fluid_physics.py")}),
    Case("carried", f"grains carried to the mean flow at y = {CARRIED_HEIGHTS[0]:g} to "
         f"{CARRIED_HEIGHTS[1]:g} d", "bedload.closed_forms.relaxed_slip in the flow "
         "table's U_e", carried_scene, carried_measure,
         {"carried velocity": (2e-3, "LIGGGHTS' flow fit: 1e-3 relative + 1e-3 u* "
                               "(equivalence row log_law_flow)")}),
    Case("fixed-row-load", "the packed paper bed in still water, load on its fixed row",
         "the submerged weight of the loose grains", bed_scene, bed_measure,
         {"fixed-row load / submerged weight": (1e-2, f"{TESTS}/test_bed_physics.py")}),
)}
