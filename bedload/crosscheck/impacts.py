"""Suite 1, impacts: the benchmarks of Chung & Ooi (2011) adapted to the linear
spring-dashpot with Coulomb friction (bedload.crosscheck.impact_theory), each in every
code against its exact result.

Many impacts share one scene: each impact is two bodies (a grain and its target,
fixed or free) in its own cell of a wide periodic domain, without gravity or fluid,
its line of centres turned by the golden angle from the last impact's (so every code meets
every direction and sign), touching at a known time (`phase` of a step after N_FREE
free steps). Frames and contacts are saved at every step.

Tests: normal impacts of a pair and onto a fixed grain (force-time history, peak force,
contact duration, restitution); restitution swept through eta_n (both normal rules);
oblique impacts at one speed over 5-85 degrees and at one normal speed with growing
tangential speed (tangential restitution, rebound spin, rebound angle of the contact
point: exact in gross sliding; the sticking range and its threshold); normal impacts with
spin; a pair spinning the same way and a counter-rotating pair (contact points moving
together: nothing changes, a sign-convention test).

Each code is compared with the exact result of its own law, its normal rule and
rotational inertia (bedload.engines.normal_rule, inertia: the engines clip the total
normal force, LIGGGHTS spins 2/5 m r^2 of its data-file density); where that differs from
the scene's law, a second record compares with the scene's law and names the row of the
equivalence table that explains the difference.

The grains and contacts are the setup's (bedload.crosscheck.setup): Table 1's, or a
user's scene's (its diameter, density, inertia, kn, ks, dashpots, friction and normal
rule), always dry, without gravity or caps; the step gives the scene's pair the omega_0
dt of Table 1's at DT, so every contact keeps its ~500 steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .. import engines
from ..analysis.figures import subplots
from ..constants import A3
from ..scene import Scene
from ..stability import contact_duration, restitution
from .figures import code_style
from .setup import TABLE1, physics
from .impact_theory import (Pair, normal_force, oscillator, peak_force, rebound,
                            rebound_angle, sliding_threshold)
from .tolerances import Tolerances

NUMBER = 1
NAME = "impacts"
TITLE = "Impacts (Chung & Ooi 2011, linear spring-dashpot with Coulomb friction)"

DT = 2e-8  # s: ~500 steps per contact of Table 1 (t_c = 9.5e-6 s for a pair)
SPEED = 0.2  # m/s, the speed of the oblique sweep (the normal speed of the others)
N_FREE = 10  # free steps before the touch
CELL = 4.0  # d per impact
GOLDEN = math.pi * (3.0 - math.sqrt(5.0))  # rad between the lines of centres of two impacts
PHASES = (0.125, 0.375, 0.625, 0.875)  # where in its step a normal impact touches
E_SWEEP = (0.1, 0.3, 0.5, 0.7, 0.9, 0.99)  # restitution onto a fixed grain, "paper" rule
E_SWEEP_QUICK = (0.1, 0.5, 0.99)
RULES = ("clip", "paper")  # each restitution of the sweep has a scene of each rule
HALF = "@half-dt"  # a case's run at half its step is named NAME@half-dt
SLIDE_MARGIN = 1.05  # an impact is tested as sliding from this factor above the threshold
TARGET_MASS_RATIO = 1000.0  # the free target's mass in grain masses: far heavier
MU_LOW = 0.1  # a low friction widens the range of gross sliding, as in Chung & Ooi's tests


@dataclass(frozen=True)
class Impact:
    """One impact of a scene: a grain onto its target (`target`, fixed or a free grain) in
    its own cell; `test` the kind of test it serves, `case` its label there."""

    test: str
    case: str
    target: str  # "fixed" or "pair"
    vn: float  # m/s, approach along the line of centres
    vt: float = 0.0  # m/s, tangential velocity of the grain relative to the target
    w_g: float = 0.0  # rad/s, spins of grain and target
    w_b: float = 0.0
    phase: float = 0.5


@dataclass(frozen=True)
class Case:
    """A scene of the suite, by the name a user selects it by: its impacts, the scene at
    the suite's step and its twin at half the step (None with quick) for the time-step
    error. `borrows`: {code: the name of the case whose runs that code is measured from},
    for a code whose own normal rule is not this scene's: the two scenes differ in that
    rule alone, which a code that has no other rule does not read, so the other case's
    runs are this one's. `batch`: the case holds the tangential impacts, whose sticking
    range is judged too."""

    name: str
    impacts: tuple
    scene: Scene
    twin: Scene | None
    borrows: dict = field(default_factory=dict)
    batch: bool = False

    @property
    def twin_name(self) -> str:
        return self.name + HALF

    def codes(self, codes) -> tuple:
        """The codes of `codes` that run this case's own scene."""
        return tuple(c for c in codes if c not in self.borrows)


def batches(base: Scene | None) -> list[tuple]:
    """(name, mu, low-friction sweep) of the batch scenes: the setup's friction (with the
    normal impacts), and MU_LOW where the setup's friction is higher (a scene with
    mu <= MU_LOW is its own low-friction sweep)."""
    mu = physics(base).contact.mu
    main = [(f"batch-mu{mu:g}", mu, False)]
    return main + ([(f"batch-mu{MU_LOW:g}", MU_LOW, True)] if mu > MU_LOW else [])


def _impacts(quick: bool, mu_sweep: bool, d: float, friction: bool = True) -> list[Impact]:
    """The impacts of one batch scene (grains of diameter d): the normal impacts (the
    setup's friction only), the oblique sweep, constant normal speed with growing
    tangential speed, spin, and the spinning pairs. Without friction (mu = 0) only the
    normal impacts and the counter-rotating pairs (nothing tangential may change)."""
    step = 10 if quick else 5
    out = []
    if not mu_sweep:
        for k, phase in enumerate(PHASES[::2] if quick else PHASES):
            out += [Impact("normal", f"fixed#{k}", "fixed", SPEED, phase=phase),
                    Impact("normal", f"pair#{k}", "pair", SPEED, phase=phase)]
    if not friction:
        return out + [Impact("counter-rotating", f"R w/vn={r:g}", "pair", SPEED,
                           w_g=r * SPEED / (0.5 * d), w_b=-r * SPEED / (0.5 * d))
                      for r in (1.0, 4.0)]
    for angle in range(5, 90, step):
        a = math.radians(angle)
        out.append(Impact("oblique", f"{angle}deg", "fixed", SPEED * math.cos(a),
                        SPEED * math.sin(a)))
    ratios = (0.5, 2.0, 8.0) if quick else (0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0)
    for r in ratios:
        out.append(Impact("tangential", f"vt/vn={r:g}", "fixed", 0.5 * SPEED, r * 0.5 * SPEED))
    spins = (-4.0, -1.0, 1.0, 4.0) if quick else (-8.0, -4.0, -2.0, -1.0, 1.0, 2.0, 4.0, 8.0)
    for r in spins:
        out.append(Impact("spin", f"R w/vn={r:g}", "fixed", SPEED, w_g=r * SPEED / (0.5 * d)))
    if not mu_sweep:
        for r in (1.0, 4.0):
            w = r * SPEED / (0.5 * d)
            out += [Impact("pair-spin", f"R w/vn={r:g}", "pair", SPEED, w_g=w, w_b=w),
                    Impact("counter-rotating", f"R w/vn={r:g}", "pair", SPEED, w_g=w, w_b=-w)]
    return out


def _restitution_impacts(quick: bool) -> list[Impact]:
    """Grains onto fixed grains (Chung & Ooi's test 3 is against a wall): the pair of the
    same eta_n would sit at zeta sqrt(2), below e = 0.01 at the sweep's end."""
    phases = PHASES[::2] if quick else PHASES
    return [Impact("restitution", f"fixed#{k}", "fixed", SPEED, phase=phase)
            for k, phase in enumerate(phases)]


def _layout(impacts: list[Impact], dt: float, d: float) -> tuple[list[dict], float]:
    """Bodies (grain then target per impact, diameter d) and the domain width."""
    bodies = []
    for k, u in enumerate(impacts):
        centre = np.array([(k + 0.5) * CELL * d, 2.0 * d])
        n = np.array([math.cos(k * GOLDEN), math.sin(k * GOLDEN)])
        t = np.array([-n[1], n[0]])
        gap = u.vn * dt * (N_FREE + u.phase)
        grain = centre + 0.5 * (d + gap) * n
        target = centre - 0.5 * (d + gap) * n
        v_rel = -u.vn * n + u.vt * t
        share = 1.0 if u.target == "fixed" else 0.5
        v_g, v_b = share * v_rel, (share - 1.0) * v_rel
        bodies.append(dict(x=float(grain[0]), y=float(grain[1]), vx=float(v_g[0]),
                           vy=float(v_g[1]), omega=u.w_g))
        if u.target == "fixed":
            bodies.append(dict(x=float(target[0]), y=float(target[1]), fixed=True))
        else:
            bodies.append(dict(x=float(target[0]), y=float(target[1]), vx=float(v_b[0]),
                               vy=float(v_b[1]), omega=u.w_b))
    return bodies, len(impacts) * CELL * d


def base_scene(impacts: list[Impact], dt: float, mu: float | None = None,
               eta_n: float | None = None, rule: str | None = None,
               base: Scene | None = None) -> Scene:
    """An impact scene: the setup's grains and contacts (Table 1's by default; mu, eta_n
    and the normal rule the setup's unless given) without caps (the law of Chung & Ooi's
    tests; Table 1's es_max = 3.5 N would bind in the sliding impacts at mu = 0.5, where
    mu e_n reaches 4 N), no gravity, no fluid, frames and contacts at every step, long
    enough for every impact to touch and part."""
    own = physics(base).to_dict()
    c = own["contact"]
    bodies, width = _layout(impacts, dt, own["particles"]["diameter"])
    probe = Scene.from_dict({
        "particles": own["particles"],
        "fluid": {"enabled": False}, "turbulence": {"enabled": False},
        "run": {"gravity": 0.0}, "domain": {"width": width},
        "contact": {**c, "mu": c["mu"] if mu is None else mu,
                    "eta_n": c["eta_n"] if eta_n is None else eta_n,
                    "normal_rule": c["normal_rule"] if rule is None else rule,
                    "en_max": math.inf, "es_max": math.inf},
        "time": {"dt": dt, "duration": dt}, "output": {"every": dt, "contacts": True},
        "body": bodies})
    c = probe.contact
    longest = max(contact_duration(*oscillator(c.kn, c.eta_n, m)[:2], r)
                  for m in (probe.mass, 0.5 * probe.mass) for r in ("paper", "clip"))
    duration = (N_FREE + 1) * dt + 1.3 * longest + 20 * dt
    return probe.replace(**{"time.duration": round(duration / dt) * dt})


def dry_pair_omega(scene: Scene) -> float:
    """omega_0 of a dry pair of the scene's grains (m* = m / 2, no added mass)."""
    d = scene.particles.diameter
    return math.sqrt(scene.contact.kn / (0.5 * scene.particles.density * A3 * d**3))


def impact_dt(base: Scene | None) -> float:
    """DT for Table 1; for a scene, the step at which its pair has Table 1's omega_0 dt
    (the tolerances scaled by omega_dt and step_error stay what they are)."""
    return DT * (dry_pair_omega(TABLE1) / dry_pair_omega(physics(base)))


def skip(base: Scene) -> str:
    """Why the scene has no impacts to test ("" where it has): an overdamped pair does
    not rebound."""
    d, c = base.particles.diameter, base.contact
    m_star = 0.5 * base.particles.density * A3 * d**3
    zeta = c.eta_n / (2.0 * math.sqrt(m_star * c.kn))
    if zeta >= 1.0:
        return (f"its contacts are overdamped (zeta = {zeta:.3g} for a dry pair of its "
                f"grains): an impact does not rebound, and the closed forms need zeta < 1")
    return ""


# -- measurement ------------------------------------------------------------------------
def _arrays(result):
    """Frame columns as (frames, bodies) arrays, in time order."""
    f = result.frames.sort_values(["t", "id"])
    n = int(f["id"].max()) + 1
    cols = {k: f[k].to_numpy().reshape(-1, n) for k in
            ("t", "x_unwrapped", "y", "vx", "vy", "omega", "ncontact")}
    cols["t"] = cols["t"][:, 0]
    return cols


def measure(result, impacts: list[Impact]) -> list[dict | None]:
    """For each impact, what the code did: relative normal and tangential velocity
    before and after in the frame of the mid-contact line of centres, the angle that line
    turned through while in contact, spins, the time the surfaces parted and the normal
    force at every frame. None where the impact did
    not touch or had not parted by the end."""
    a = _arrays(result)
    times = a["t"]
    contacts = result.contacts
    step = result.scene.time.dt
    d = result.scene.particles.diameter
    out = []
    for k, u in enumerate(impacts):
        g, b = 2 * k, 2 * k + 1
        touching = np.flatnonzero(a["ncontact"][:, g] > 0)
        if touching.size == 0 or a["ncontact"][-1, g] > 0:
            out.append(None)
            continue

        def centres(row):
            return np.array([a["x_unwrapped"][row, g] - a["x_unwrapped"][row, b],
                             a["y"][row, g] - a["y"][row, b]])

        ends = [centres(r) / np.linalg.norm(centres(r)) for r in (touching[0], touching[-1])]
        n = (ends[0] + ends[1]) / np.linalg.norm(ends[0] + ends[1])
        turn = float(abs(math.atan2(ends[0][0] * ends[1][1] - ends[0][1] * ends[1][0],
                                    ends[0] @ ends[1])))
        t = np.array([-n[1], n[0]])
        dv = [np.array([a["vx"][r, g] - a["vx"][r, b], a["vy"][r, g] - a["vy"][r, b]])
              for r in (0, -1)]
        vn1 = float(dv[1] @ n)
        w_g1, w_b1 = float(a["omega"][-1, g]), float(a["omega"][-1, b])
        rows = contacts[((contacts["i"] == g) & (contacts["j"] == b))
                        | ((contacts["i"] == b) & (contacts["j"] == g))]
        force = np.zeros(times.size)
        force[np.rint(rows["t"].to_numpy() / step).astype(int)] = rows["fn"].to_numpy()
        out.append(dict(vn0=float(-dv[0] @ n), vt0=float(dv[0] @ t), vn1=vn1, turn=turn,
                        vt1=float(dv[1] @ t), w_g1=w_g1, w_b1=w_b1,
                        slip1=float(dv[1] @ t) - 0.5 * d * (w_g1 + w_b1),
                        t_part=float(times[-1] - (np.linalg.norm(centres(-1)) - d) / vn1),
                        peak=float(force.max()), force=force, times=times))
    return out


# -- each code's own law --------------------------------------------------------------
def laws(code: str, scene: Scene, inertia: bool = True) -> list[tuple]:
    """(law, normal rule, rotational inertia): "own", the law the code integrates, and
    where that differs from the scene's (in the normal rule, or in the inertia when
    `inertia`), "scene", the scene's law."""
    own = ("own", engines.normal_rule(code, scene), engines.inertia(code, scene))
    differs = own[1] != scene.contact.normal_rule or \
        (inertia and abs(own[2] / scene.inertia - 1.0) > 1e-12)
    return [own] + ([("scene", scene.contact.normal_rule, scene.inertia)] if differs else [])


def target_pair(target: str, scene: Scene, inertia: float) -> Pair:
    m, r = scene.mass, 0.5 * scene.particles.diameter
    if target == "fixed":
        return Pair(m, inertia, math.inf, math.inf, r)
    return Pair(m, inertia, m, inertia, r)


def _zeta(scene: Scene, m_star: float) -> float:
    return oscillator(scene.contact.kn, scene.contact.eta_n, m_star)[1]


def step_error(scene: Scene, m_star: float) -> float:
    """What a step-wise contact gets wrong of the rebound speed, relative to the approach
    speed: the dashpot impulse of the part of a step before the touch (and after the
    release) that the step counts, eta_n v_n dt / m* = 2 zeta omega_0 dt, plus the
    leapfrog's second-order error over the oscillation, (omega_0 dt)^2."""
    omega, zeta, _ = oscillator(scene.contact.kn, scene.contact.eta_n, m_star)
    h = omega * scene.time.dt
    return 2.0 * zeta * h + h * h


def sliding_error(scene: Scene, m_star: float, turn: float) -> float:
    """What the closed form of gross sliding leaves out, relative to the friction impulse
    mu J_n: the step error of J_n (step_error), and the turn of the line of centres
    while in contact (the closed form holds for a fixed normal): a normal impulse tilted
    by up to `turn` puts up to turn J_n along the tangent, turn / mu of mu J_n."""
    return step_error(scene, m_star) + turn / scene.contact.mu


def threshold_or_none(pair: Pair, scene: Scene, e: float) -> float | None:
    """The sliding threshold (impact_theory.sliding_threshold) of the scene's contact,
    or None where it has no closed form (a shear spring too stiff for its normal one:
    ks m* (1/m* + R^2 (1/I_g + 1/I_b)) > kn)."""
    c = scene.contact
    try:
        return sliding_threshold(pair, c.mu, e, c.kn, c.ks)
    except ValueError:
        return None


NO_THRESHOLD = ("ks m* (1/m* + R^2 (1/I_g + 1/I_b)) > kn for its contacts: which "
                "impacts slide from touch to release has no closed form, so neither has "
                "their rebound")


def t_touch(impact: Impact, scene: Scene) -> float:
    """When the surfaces meet: the free flight of the start gap (exact in both schemes)."""
    return scene.time.dt * (N_FREE + impact.phase)


# -- comparisons ------------------------------------------------------------------------
def _compare_normal(found, scene, impact, m, code, history: bool, note: str = ""):
    c = scene.contact
    m_star = target_pair(impact.target, scene, scene.inertia).m_star
    omega, zeta, _ = oscillator(c.kn, c.eta_n, m_star)
    omega_dt = omega * scene.time.dt
    own_rule_ = engines.normal_rule(code, scene)
    t_own = contact_duration(omega, zeta, own_rule_)
    for law, rule, _ in laws(code, scene, inertia=False):
        common = dict(test=impact.test, case=impact.case, code=code, scene=scene, law=law,
                      rule=rule, zeta=zeta, phase=impact.phase, note=note)
        t_c = contact_duration(omega, zeta, rule)
        # against the scene's law, the difference of the two rules' closed forms is the
        # bound of row no_tension (bedload.crosscheck.tolerances: value "case")
        gap = (lambda value: {"no_tension": value}) if law == "scene" else (lambda value: None)
        found.compare("impacts.restitution", quantity="restitution", value=m["vn1"] / m["vn0"],
                      reference=restitution(zeta, rule), scale=step_error(scene, m_star),
                      case_bounds=gap(abs(restitution(zeta, own_rule_) - restitution(zeta, rule))),
                      **common)
        found.compare("impacts.contact_duration", quantity="contact duration",
                      value=m["t_part"] - t_touch(impact, scene), reference=t_c, unit="s",
                      scale=omega_dt, case_bounds=gap(abs(t_own / t_c - 1.0)), **common)
        if history:
            f_peak = peak_force(c.kn, c.eta_n, m_star, impact.vn)
            found.compare("impacts.peak_force", quantity="peak force", value=m["peak"],
                          reference=f_peak, unit="N", scale=omega_dt, **common)
            error, shift = history_error(m["times"] - t_touch(impact, scene), m["force"],
                                         c.kn, c.eta_n, m_star, impact.vn, rule, t_c,
                                         scene.time.dt)
            t = np.linspace(0.0, max(t_c, t_own), 2001)
            rules_gap = math.sqrt(np.mean(
                (normal_force(t, c.kn, c.eta_n, m_star, impact.vn, own_rule_, t_own)
                 - normal_force(t, c.kn, c.eta_n, m_star, impact.vn, rule, t_c)) ** 2)) \
                / f_peak
            found.compare("impacts.force_history", quantity="force history (rms / peak)",
                          value=error, reference=0.0,
                          scale=history_scale(c.eta_n, zeta, impact.vn, rule, f_peak, omega_dt),
                          alignment_dt=shift / scene.time.dt, case_bounds=gap(rules_gap),
                          **common)


def history_scale(eta_n: float, zeta: float, vn: float, rule: str, f_peak: float,
                  omega_dt: float) -> float:
    """The scale of the force history's tolerance (history_error): omega_0 dt, plus the
    jump the exact curve ends on (the "paper" rule: the dashpot's tension eta_n e v_n at
    the closing overlap; none for the clip rule) over F_peak, times sqrt(omega_0 dt / pi),
    the rms of one frame in the ~pi / (omega_0 dt) of the contact that may lie on the
    other side of it."""
    end = eta_n * restitution(zeta, rule) * vn if rule == "paper" else 0.0
    return omega_dt + end / f_peak * math.sqrt(omega_dt / math.pi)


def history_error(t, force, kn, eta_n, m_star, vn, rule, t_c, dt) -> tuple[float, float]:
    """rms over the contact of (F_code - F_exact) / F_peak, with the exact curve shifted
    by the part of a step (within +-1.5 dt) that fits best: each code saves the force of
    a step at its own instant within it. `t` from the touch. Returns (error, shift)."""
    window = (t >= -2.0 * dt) & (t <= t_c + 2.0 * dt)
    f_peak = peak_force(kn, eta_n, m_star, vn)
    best = (math.inf, 0.0)
    for shift in np.linspace(-1.5 * dt, 1.5 * dt, 61):
        exact = normal_force(t[window] - shift, kn, eta_n, m_star, vn, rule, t_c)
        best = min(best, (math.sqrt(np.mean((force[window] - exact) ** 2)) / f_peak,
                          float(shift)))
    return best


def _compare_tangential(found, scene, impact, m, code):
    """The friction impulse against its Coulomb bound; in gross sliding (and with no
    slip at all) tangential restitution, spin and the rebound angle of the contact point,
    each judged by the error of the change it undergoes. Against the scene's law the
    closed forms of the code's own law bound the rows no_tension and inertia."""
    c = scene.contact
    radius = 0.5 * scene.particles.diameter
    own_rule_, own_k = engines.normal_rule(code, scene), engines.inertia(code, scene)
    for law, rule, inertia in laws(code, scene):
        pair = target_pair(impact.target, scene, inertia)
        e = restitution(_zeta(scene, pair.m_star), rule)
        s0 = impact.vt - pair.radius * (impact.w_g + impact.w_b)
        threshold = threshold_or_none(pair, scene, e)
        if threshold is None and s0 != 0.0:
            continue  # no closed form: the gap is recorded once per batch (_sticking)
        common = dict(test=impact.test, case=impact.case, code=code, scene=scene, rule=rule,
                      k2=pair.k2, mu=c.mu, slip_ratio=abs(s0) / impact.vn, threshold=threshold)
        if s0 == 0.0:  # the contact points move together: nothing may change
            for quantity, value in (("tangential velocity change / vn", m["vt1"] - m["vt0"]),
                                    ("spin change R / vn", radius * (m["w_g1"] - impact.w_g))):
                found.compare("impacts.no_slip", quantity=quantity, value=value / impact.vn,
                              reference=0.0, law=law, **common)
            continue
        if abs(s0) < SLIDE_MARGIN * threshold * impact.vn:
            continue  # sticking: no closed form (see _sticking)
        # the exact result for the approach the code met: its velocities resolved on the
        # mid-contact line of centres
        vn, vt = m["vn0"], m["vt0"]

        def exact(rule_, inertia_):
            pair_ = target_pair(impact.target, scene, inertia_)
            return rebound(pair_, vn, vt, impact.w_g, impact.w_b, c.mu,
                           restitution(_zeta(scene, pair_.m_star), rule_))

        ex = exact(rule, inertia)
        # (own rule, scene inertia) between the two laws: each row's share of the gap
        steps = (exact(own_rule_, own_k), exact(own_rule_, inertia), ex) if law == "scene" \
            else None

        def gaps(of, norm):
            if steps is None:
                return None
            own, mid, scene_ = (of(x) for x in steps)
            return {"inertia": abs(own - mid) / abs(norm),
                    "no_tension": abs(mid - scene_) / abs(norm)}

        scale = dict(scale=sliding_error(scene, pair.m_star, m["turn"]))
        if impact.vt:
            norm = ex["vt"] / vt - 1.0
            found.compare("impacts.sliding", quantity="tangential restitution e_t",
                          value=m["vt1"] / vt, reference=ex["vt"] / vt, norm=norm, law=law,
                          case_bounds=gaps(lambda x: x["vt"] / vt, norm), **scale, **common)
        else:
            norm = ex["vt"] / vn
            found.compare("impacts.sliding", quantity="tangential velocity / vn",
                          value=m["vt1"] / vn, reference=ex["vt"] / vn, norm=norm, law=law,
                          case_bounds=gaps(lambda x: x["vt"] / vn, norm), **scale, **common)
        norm = radius * (ex["w_g"] - impact.w_g) / vn
        found.compare("impacts.sliding", quantity="rebound spin R w' / vn",
                      value=radius * m["w_g1"] / vn, reference=radius * ex["w_g"] / vn,
                      norm=norm, law=law, case_bounds=gaps(lambda x: radius * x["w_g"] / vn,
                                                           norm), **scale, **common)
        # the angle's error follows from those of the slip and of the rebound speed
        s0 = vt - pair.radius * (impact.w_g + impact.w_b)
        d_slip = scale["scale"] * abs(ex["slip"] - s0)
        d_vn = step_error(scene, pair.m_star) * vn
        spread = math.degrees((abs(ex["vn"]) * d_slip + abs(ex["slip"]) * d_vn)
                              / (ex["slip"] ** 2 + ex["vn"] ** 2))
        found.compare("impacts.rebound_angle", quantity="rebound angle of the contact point",
                      value=rebound_angle(m["slip1"], m["vn1"]),
                      reference=rebound_angle(ex["slip"], ex["vn"]), scale=spread, unit="deg",
                      law=law, case_bounds=gaps(lambda x: rebound_angle(x["slip"], x["vn"]),
                                                1.0), **common)


def impulse_ratio(m: dict, pair: Pair, mu: float) -> float:
    """|J_t| / (mu J_n) from the measured velocity changes."""
    jn = pair.m_star * (m["vn0"] + m["vn1"])
    return abs(m["vt1"] - m["vt0"]) * pair.m_star / (mu * jn)


def _sticking(found, scene, impacts, measured, code, step_deg):
    """The sticking range of the oblique sweep: each sticking impact's impulse ratio, and
    the angle from which every impact of the sweep slides (|J_t| reaches mu J_n), which
    lies at most one step of the sweep above the predicted threshold tan theta = s0/vn
    (below it, the tangential spring's rebound may still give |J_t| = mu J_n)."""
    tol = found.tolerances["impacts.sliding"]
    c = scene.contact
    pair = target_pair("fixed", scene, engines.inertia(code, scene))
    e = restitution(_zeta(scene, pair.m_star), engines.normal_rule(code, scene))
    threshold = threshold_or_none(pair, scene, e)
    if threshold is None:
        found.gap("oblique", f"the sliding impacts, {code}, mu = {c.mu:g}", NO_THRESHOLD)
        return
    if not any(u.test == "oblique" for u in impacts):
        return  # no friction: no oblique sweep (bedload.crosscheck.impacts._impacts)
    sweep = [(float(u.case.removesuffix("deg")), impulse_ratio(m, pair, c.mu),
              tol.limit(sliding_error(scene, pair.m_star, m["turn"])))
             for u, m in zip(impacts, measured) if u.test == "oblique" and m is not None]
    for angle, ratio, _ in sweep:
        if math.tan(math.radians(angle)) < SLIDE_MARGIN * threshold:
            found.report(test="oblique", case=f"{angle:g}deg", quantity="|J_t| / (mu J_n), "
                         "sticking", code=code, scene=scene, value=ratio, k2=pair.k2, mu=c.mu)
    first = None
    for angle, ratio, limit in reversed(sweep):
        if abs(ratio - 1.0) > limit:
            break
        first = angle
    if first is None:
        found.gap("oblique", f"sliding threshold, {code}, mu = {c.mu:g}",
                  "no angle of the sweep reached gross sliding")
        return
    predicted = math.degrees(math.atan(threshold))
    found.compare("impacts.sliding_threshold", test="oblique", case=f"mu={c.mu:g}",
                  quantity="first angle of gross sliding", code=code, scene=scene,
                  value=first, reference=predicted + step_deg, unit="deg", law="own",
                  k2=pair.k2, mu=c.mu, predicted=predicted)


# -- the suite ----------------------------------------------------------------------------
def _eta_for(e_target: float, scene: Scene) -> float:
    """eta_n giving an impact onto a fixed grain the restitution e_target under the
    "paper" rule, found by bisection on bedload.stability.restitution."""
    lo, hi = 0.0, 1.0 - 1e-12
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if restitution(mid, "paper") > e_target else (lo, mid)
    zeta = 0.5 * (lo + hi)
    return 2.0 * zeta * math.sqrt(scene.mass * scene.contact.kn)


def scenes(quick: bool, base: Scene | None = None) -> dict:
    """{name: Case} of the setup (`base`, None: Table 1): the batches, and the restitution
    sweep with a scene of each normal rule per restitution, which a code of another rule
    than a scene's borrows from the scene of its own."""
    d = physics(base).particles.diameter
    step = impact_dt(base)

    def twin(impacts, **keys):
        return None if quick else base_scene(impacts, 0.5 * step, base=base, **keys)

    out = {}
    for name, mu, sweep in batches(base):
        impacts = tuple(_impacts(quick, sweep, d, friction=mu > 0))
        out[name] = Case(name, impacts, base_scene(impacts, step, mu=mu, base=base),
                         twin(impacts, mu=mu), batch=True)
    impacts = tuple(_restitution_impacts(quick))
    probe = base_scene(impacts, step, base=base)
    for e in (E_SWEEP_QUICK if quick else E_SWEEP):
        eta = _eta_for(e, probe)
        for rule in RULES:
            scene = base_scene(impacts, step, eta_n=eta, rule=rule, base=base)
            borrows = {code: _restitution_name(e, own) for code in engines.NAMES
                       if (own := engines.normal_rule(code, scene)) != rule}
            out[_restitution_name(e, rule)] = Case(
                _restitution_name(e, rule), impacts, scene, twin(impacts, eta_n=eta, rule=rule),
                borrows)
    return out


def _restitution_name(e: float, rule: str) -> str:
    return f"restitution-e{e:g}-{rule}"


@dataclass
class Findings:
    """What the comparison of one case's runs finds, in order, before it is kept: the
    comparisons (a tolerance's name and Context.compare's keywords), the values reported
    beside them and the gaps. The comparisons at half the step are not kept: their signed
    errors give those at the step their time-step error."""

    tolerances: Tolerances
    entries: list = field(default_factory=list)

    def compare(self, tolerance: str, **kw):
        self.entries.append(("compare", tolerance, kw))

    def report(self, **kw):
        self.entries.append(("report", None, kw))

    def gap(self, test: str, what: str, why: str):
        self.entries.append(("gap", None, dict(test=test, what=what, why=why)))

    def deviations(self) -> dict:
        """{comparison: its signed error}: against its own exact result, since the start
        gap, and so the line of centres at the touch, changes with dt."""
        return {_key(kw): _deviation(self.tolerances[tol], kw)
                for kind, tol, kw in self.entries if kind == "compare"}

    def keep(self, ctx, half: dict):
        """Record every finding in `ctx`, each comparison with the time-step error 2
        |err(dt) - err(dt/2)| (first order in dt, as the touch within a step makes it)
        where `half`, the deviations at dt/2, has it."""
        for kind, tol, kw in self.entries:
            if kind == "report":
                ctx.report(**kw)
            elif kind == "gap":
                ctx.gap(**kw)
            else:
                if _key(kw) in half:
                    kw["dt_error"] = 2.0 * abs(_deviation(self.tolerances[tol], kw)
                                               - half[_key(kw)])
                ctx.compare(tol, **kw)


def _key(kw):
    return (kw["test"], kw["case"], kw["quantity"], kw["code"], kw.get("law", "scene"))


def _deviation(tol, kw) -> float:
    return tol.deviation(kw["value"], kw["reference"], kw.get("norm"))


def run(ctx, cases=None):
    every = scenes(ctx.quick, ctx.base)
    wanted = set(cases or every)
    wanted |= {lender for name in wanted for lender in every[name].borrows.values()}
    chosen = [case for name, case in every.items() if name in wanted]
    jobs = [job for case in chosen
            for job in ctx.jobs(case.name, case.scene, case.codes(ctx.codes))]
    jobs += [job for case in chosen if case.twin is not None
             for job in ctx.jobs(case.twin_name, case.twin, case.codes(ctx.codes))]
    outcomes = ctx.run(jobs)
    rows = []
    for case in chosen:
        half = {}
        if case.twin is not None:
            half = _compare_case(ctx, case, every, outcomes, [], at_half=True).deviations()
        _compare_case(ctx, case, every, outcomes, rows).keep(ctx, half)
    main = batches(ctx.base)[0]
    if main[0] in wanted:
        _heavy_gap(ctx, every[main[0]].scene)
    if len(batches(ctx.base)) == 1:
        ctx.gap("oblique", f"the sweep at mu = {MU_LOW:g}", f"the setup's own friction, "
                f"mu = {main[1]:g}, is no higher: its batch is the low-friction sweep")
    table = pd.DataFrame(rows)
    ctx.table("impacts", table)
    _figures(ctx, {case.name: case for case in chosen}, outcomes, table)


def _figures(ctx, chosen: dict, outcomes, table: pd.DataFrame):
    """Force-time history of the normal impacts, restitution against zeta, and the
    oblique sweeps (e_t, rebound spin, rebound angle) against the exact sliding curves."""
    names = [name for name, _, _ in batches(ctx.base)]
    main = names[0]
    if main in chosen:
        scene, impacts = chosen[main].scene, chosen[main].impacts
        c = scene.contact
        fig, axes = subplots(1, 2, figsize=(10, 3.8))
        for ax, target in zip(axes, ("fixed", "pair")):
            k = next(i for i, u in enumerate(impacts) if u.test == "normal" and u.target == target)
            impact = impacts[k]
            m_star = target_pair(target, scene, scene.inertia).m_star
            omega, zeta, _ = oscillator(c.kn, c.eta_n, m_star)
            f_peak = peak_force(c.kn, c.eta_n, m_star, impact.vn)
            t_c = contact_duration(omega, zeta, "paper")
            tt = np.linspace(-0.05, 1.1, 600) * t_c
            for rule, ls in (("paper", "-"), ("clip", "--")):
                ax.plot(tt / t_c, normal_force(tt, c.kn, c.eta_n, m_star, impact.vn, rule,
                                               contact_duration(omega, zeta, rule)) / f_peak,
                        "k", ls=ls, lw=1, label=f"exact, {rule} rule")
            for code in ctx.codes:
                o = outcomes.get((main, code))
                if o is None or not o.finished:
                    continue
                m = measure(o.result, impacts)[k]
                if m is None:
                    continue
                t = m["times"] - t_touch(impact, scene)
                sel = slice(None, None, max(1, int(t_c / scene.time.dt / 40)))
                ax.plot(t[sel] / t_c, m["force"][sel] / f_peak, ls="none", ms=4, mfc="none",
                        **code_style(code))
            ax.set_xlim(-0.05, 1.1)
            ax.set_xlabel("t / t_c")
            ax.set_ylabel("F_n / F_peak")
            ax.set_title(f"normal impact, {target} target (zeta = {zeta:.4f})", fontsize=9)
            ax.legend(fontsize=7)
        fig.tight_layout()
        ctx.figure(fig, "force_history")

    sweep = [r for r in ctx.records if r["suite"] == "impacts" and r["test"] == "restitution"
             and r["quantity"] == "restitution" and r["law"] == "own"]
    if sweep:
        fig, ax = subplots(figsize=(6, 4))
        z = np.linspace(0.0, 0.95, 200)
        for rule, ls in (("paper", "-"), ("clip", "--")):
            ax.plot(z, [restitution(v, rule) for v in z], "k", ls=ls, lw=1,
                    label=f"exact, {rule} rule")
        for code in ctx.codes:
            own = [r for r in sweep if r["code"] == code]
            for rule, fill in (("paper", "full"), ("clip", "none")):
                pts = [r for r in own if r["rule"] == rule]
                if pts:
                    style = code_style(code)
                    style["label"] = f"{code}, {rule}"
                    ax.plot([r["zeta"] for r in pts], [r["value"] for r in pts], ls="none",
                            fillstyle=fill, **style)
        ax.set_xlabel("damping ratio zeta")
        ax.set_ylabel("restitution e")
        ax.legend(fontsize=7)
        fig.tight_layout()
        ctx.figure(fig, "restitution")

    for name in reversed(names):
        if name not in chosen or table.empty:
            continue
        scene = chosen[name].scene
        d = scene.particles.diameter
        rows = table[(table["scene"] == name) & (table["test"] == "oblique")]
        if rows.empty:
            continue
        c = scene.contact
        fig, axes = subplots(1, 3, figsize=(13, 3.8))
        angles = np.linspace(1.0, 89.0, 300)
        k2_done = set()
        for code in ctx.codes:
            for law, rule, inertia in laws(code, scene)[:1]:
                pair = target_pair("fixed", scene, inertia)
                if round(pair.k2, 6) in k2_done:
                    continue
                k2_done.add(round(pair.k2, 6))
                e = restitution(oscillator(c.kn, c.eta_n, pair.m_star)[1], rule)
                threshold = threshold_or_none(pair, scene, e)
                if threshold is None:
                    continue  # no closed form (a gap of the suite)
                ok = np.tan(np.radians(angles)) >= threshold
                ex = [rebound(pair, math.cos(math.radians(a)), math.sin(math.radians(a)),
                                 0.0, 0.0, c.mu, e) for a in angles]
                et = np.array([x["vt"] / math.sin(math.radians(a)) for x, a in zip(ex, angles)])
                spin = np.array([0.5 * d * x["w_g"] / math.cos(math.radians(a))
                                 for x, a in zip(ex, angles)])
                ang = np.array([rebound_angle(x["slip"], x["vn"]) for x in ex])
                for ax, y in zip(axes, (et, spin, ang)):
                    ax.plot(angles[ok], y[ok], "k", lw=1,
                            ls="-" if pair.k2 > 0.5 else "--",
                            label=f"gross sliding, K^2 = {pair.k2:.2f}")
        for code in ctx.codes:
            r = rows[rows["code"] == code]
            if r.empty:
                continue
            angle = r["case"].str.removesuffix("deg").astype(float)
            axes[0].plot(angle, r["vt1"] / r["vt0"], ls="none", mfc="none",
                         **code_style(code))
            axes[1].plot(angle, 0.5 * d * r["w_g1"] / r["vn0"], ls="none", mfc="none",
                         **code_style(code))
            axes[2].plot(angle, np.degrees(np.arctan2(r["slip1"], r["vn1"])), ls="none",
                         mfc="none", **code_style(code))
        for ax, label in zip(axes, ("tangential restitution e_t = v_t'/v_t",
                                    "rebound spin R w' / v_n",
                                    "rebound angle of the contact point (deg)")):
            ax.set_xlabel("incident angle (deg)")
            ax.set_ylabel(label)
            ax.legend(fontsize=7)
        fig.suptitle(f"oblique impacts onto a fixed grain, |v| = const, mu = {c.mu:g}",
                     fontsize=10)
        fig.tight_layout()
        ctx.figure(fig, f"oblique_mu{c.mu:g}")


def _compare_case(ctx, case: Case, every: dict, outcomes, rows, at_half: bool = False):
    """The Findings of each code's run of `case` (`at_half`: of its twin), from the run
    of the case it borrows where it does; the measured impacts go to `rows`."""
    found = Findings(ctx.tolerances)
    scene = case.twin if at_half else case.scene
    for code in ctx.codes:
        source = every[case.borrows[code]] if code in case.borrows else case
        outcome = outcomes[source.twin_name if at_half else source.name, code]
        if not outcome.finished:
            found.gap("impacts", f"{case.name} in {code}", f"the run {outcome.status}: "
                      f"{outcome.error}")
            continue
        measured = measure(outcome.result, case.impacts)
        note = "" if source is case else f"the engine's run of the " \
            f"{source.scene.contact.normal_rule} scene (its input is the same: the engines " \
            f"have no other rule)"
        for impact, m in zip(case.impacts, measured):
            if m is None:
                found.gap(impact.test, f"{impact.case} in {code} ({case.name})",
                          "the impact did not touch or had not parted by the end")
                continue
            rows.append(dict(scene=case.name, code=code, test=impact.test, case=impact.case,
                             target=impact.target, **{k: v for k, v in m.items()
                                                    if k not in ("force", "times")}))
            if impact.test in ("normal", "restitution"):
                _compare_normal(found, scene, impact, m, code, impact.test == "normal", note)
            else:
                _compare_tangential(found, scene, impact, m, code)
        if case.batch:
            _sticking(found, scene, case.impacts, measured, code, 10 if ctx.quick else 5)
    return found


def _heavy_gap(ctx, scene):
    """A grain onto a free grain TARGET_MASS_RATIO times heavier: the scene has one
    density for all grains, so the heavy grain cannot be written; the fixed grain (its
    limit) stands in. The closed forms say how far apart the two are."""
    c = scene.contact
    m = scene.mass
    heavy = m * TARGET_MASS_RATIO / (1.0 + TARGET_MASS_RATIO)
    e_fixed = restitution(oscillator(c.kn, c.eta_n, m)[1], "paper")
    e_heavy = restitution(oscillator(c.kn, c.eta_n, heavy)[1], "paper")
    t_fixed = contact_duration(*oscillator(c.kn, c.eta_n, m)[:2], "paper")
    t_heavy = contact_duration(*oscillator(c.kn, c.eta_n, heavy)[:2], "paper")
    ctx.gap("heavy", f"a grain onto a free grain {TARGET_MASS_RATIO:g} times heavier",
            f"the scene format has one particles.density for every grain (no per-body mass "
            f"or density), so the fixed grain (infinite mass) is used; the closed forms put "
            f"the heavy target's restitution {e_heavy - e_fixed:+.2e} and contact duration "
            f"{t_heavy / t_fixed - 1.0:+.2e} (relative) from the fixed one's")


def cases(quick: bool = False, base: Scene | None = None) -> list[str]:
    return list(scenes(quick, base))
