"""Suite 5, stiffness and time step: where each code's step stops being stable, beside
what `bedload check` (bedload.stability.verdict) predicts.

The map's columns are dimensionless and distinct: the mode a scene isolates, the damping
ratio zeta of its contacts and the grains' rotational inertia. With zeta fixed and dt a
fraction of dt_crit, kn only rescales time (a stiffer spring is the same experiment
faster), so every column has the one KN. The modes (each in persistent contact, where a
leapfrog past its limit grows geometrically; a single impact is over before it can):
    bed         a small dry bed (3 columns, 3 layers, a fixed row) packed under gravity:
                the check's bed lattice mode;
    ring        RING loose grains in a row pressed together around the periodic seam, no
                gravity, mu = 0: neighbours moving apart and together, each grain on two
                normal springs, the check's network of the bodies. The check's pair mode
                (m* = m/2, one spring) has no persistent contact of its own: a free pair
                parts after one impact, over before a step can grow it, and a domain
                narrower than two diameters (a pair touching itself across the seam) is
                refused; the ring is its nearest, the same spring at twice its omega^2;
    fixed       a grain resting on a fixed grain under gravity, mu = 0: the normal
                spring at m* = m;
    tangential  the same with ks = kn and mu large enough never to slip, started with a
                small spin: the tangential-rotational mode, faster there than the normal.
Each code integrates the engine-equivalent law (bedload.crosscheck.variants), so that it
integrates the law the check assumes; a disk column is predicted for LIGGGHTS with the
sphere inertia it spins every grain with.

Rows: dt as FRACTIONS of the check's dt_crit. Beside the map, the boundary: for each
column and code the observed critical step found by bisection (Bisection) to TOL,
starting from the check's prediction, and observed / predicted. And the paper's own
cases: its printed dt = 2e-5 s forced on the paper bed, kn 100 times Table 1's, sheared
beds up to tau* = 5.

For a user's scene (bedload.crosscheck.setup) the map is built around its kn and dt: every
column at the scene's kn, with its grains, its ratios ks / kn and eta_s / eta_n and its
gravity (Table 1's where it has none); beside it, in place of the paper's cases, the
scene's grains on the small bed at the scene's own dt ("scene-dt") and with kn 100 times
at that dt ("kn-100x-dt"), and the small bed sheared by the scene's flow, where it has
one.

A run's outcome comes from its record (bedload.crosscheck.evidence.classify). A cell is
    blew-up     the record shows a divergence;
    inaccurate  it finished, but a settling scene is not at rest at the end (a loose grain
                faster than REST_SPEED), or a contact overlapped deeper than the energy
                bound of the fastest approach allows (the step did not resolve it);
    stable      it finished otherwise;
    timed-out   an engine ran past its time limit: undecided, never agreement;
    failed      a crash with no sign of divergence, or frames missing: the suite fails
                (unless reference/crosscheck_allowed_failures.toml lists the run).
A cell agrees with the check when stable is predicted stable, or blew-up / inaccurate
predicted unstable; "conservative" where the check refused a step the run survived;
"unsafe" (a failure) where the check passed a step the run did not survive. A boundary
fails where the observed critical step is below the prediction by more than TOL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from ..constants import REST_SPEED
from ..data import scene_path
from ..engines import NATIVE, liggghts
from ..scene import Scene, load_scene
from ..stability import verdict
from . import figures
from .evidence import allowed_failure, classify
from .setup import TABLE1, bed, physics
from .variants import engine_equivalent

NUMBER = 5
NAME = "stiffness"
TITLE = "Stiffness and time step (the stability boundary of each mode, the paper's dt " \
        "forced, kn 100 x, tau* to 5)"

KN = 1e5  # N/m, every column's: with zeta fixed, kn rescales time only
FRACTIONS_FULL = (0.5, 0.9, 1.1, 2.0)  # dt / dt_crit
FRACTIONS_QUICK = (0.5, 2.0)
TOL = 0.02  # the bisection's bracket: hi / lo - 1
MAX_RUNS = 16  # runs of one bisection at most (from a prediction 2.5x off: 12)
SHIELDS_FULL = (1.5, 3.0, 5.0)
SHIELDS_QUICK = (5.0,)
PACKING = 0.12  # s: the small bed is at rest by ~0.08 s at a stable step
QUIET = 0.02  # s at rest after it
SHEARED = dict(full=0.05, quick=0.02)  # s of sheared flow of the tau* cells
EVERY = 1e-3
# the scenes of one or two grains: steps of the check's dt_crit they run for, and between
# frames (a leapfrog 1 % past its limit grows e-fold in ~7 steps: a few hundred steps
# carry any start past the blow-up bounds)
EXPLICIT_STEPS = 3000
EXPLICIT_EVERY = 15
RING = 4  # grains of the ring column (even: its fastest mode alternates)
SQUEEZE = 5e-5  # d: the ring's start overlaps (within the scene's start tolerance, 1e-4 d)
REST_OFFSET = 0.1  # the fixed grain's start, from its rest, in static compressions
MU_STICK = 1e3  # the tangential column's friction: its spring never slips
SPIN = 1e-4  # 1/s: the tangential column's start spin (its contact point at ~2.5e-7 m/s)
# s: the engines' slowest costs measured here (YADE, the 11-grain bed: ~45 us a step;
# with a fluid ~4 us a particle-step; start-up ~1 s), for the time limit of unstable runs
ENGINE_STEP_S = 5e-5
ENGINE_UPDATE_S = 4e-6
ENGINE_START_S = 2.0
# s: the time limit at least. A diverged state no longer runs into it (the YADE script
# stops at the speed bound, LIGGGHTS drops the grains that leave its box): it guards
# against a hang, and YADE's start-up alone takes several times ENGINE_START_S on a
# machine shared with other work, which a limit from the costs above would end
ENGINE_MIN_LIMIT_S = 120.0


@dataclass(frozen=True)
class Column:
    mode: str  # bed, ring, fixed, tangential
    zeta: float  # damping ratio of the mode's contacts
    inertia: str  # particles.inertia; "n/a" where no spin couples (mu = 0)

    @property
    def name(self) -> str:
        spin = "" if self.inertia == "n/a" else f"-{self.inertia}"
        return f"{self.mode}-zeta{self.zeta:g}{spin}"


COLUMNS_FULL = (Column("bed", 0.1, "sphere"), Column("bed", 0.5, "sphere"),
                Column("bed", 0.1, "disk"), Column("ring", 0.1, "n/a"),
                Column("ring", 0.5, "n/a"), Column("fixed", 0.1, "n/a"),
                Column("fixed", 0.5, "n/a"), Column("tangential", 0.1, "sphere"),
                Column("tangential", 0.1, "disk"))
COLUMNS_QUICK = (Column("bed", 0.1, "sphere"), Column("fixed", 0.1, "n/a"))
# one contact: three runs a code where the check is right, a few seconds in the engines
BOUNDARY_QUICK = (Column("fixed", 0.1, "n/a"),)


def _pressed(base: Scene | None) -> dict:
    """Gravity for the setup's beds and resting grains: its own, Table 1's where it has
    none (nothing would rest on the fixed grains)."""
    return {"run.gravity": TABLE1.run.gravity} if physics(base).run.gravity == 0 else {}


def small_bed(base: Scene | None = None, **changes) -> Scene:
    """The small bed (3 columns, 3 layers) of the setup's grains and contacts."""
    return bed(base, **{"bed.columns": 3, "bed.layers": 3, "domain.width": 0.0,
                        "time.packing": PACKING, "time.duration": QUIET,
                        "output.every": EVERY, "output.contacts": True, **_pressed(base),
                        **changes})


DRY = {"fluid.enabled": False, "turbulence.enabled": False}
STILL = {"fluid.shields": 0.0, "fluid.shear_velocity": None, "turbulence.enabled": False}


def map_kn(base: Scene | None) -> float:
    """The map's kn: KN for the paper, the scene's own for a scene."""
    return KN if base is None else base.contact.kn


def _damped(zeta: float, m_star: float, ks: float | None = None,
            base: Scene | None = None) -> dict:
    """Keys giving the normal spring map_kn(base) and the damping ratio zeta at reduced
    mass m*; ks (default: the setup's ratio ks / kn) and eta_s at the setup's ratio to
    eta_n (Table 1's where the setup has no normal dashpot)."""
    kn, c = map_kn(base), physics(base).contact
    ratio = c if c.eta_n > 0 else TABLE1.contact
    eta_n = 2.0 * zeta * math.sqrt(m_star * kn)
    return {"contact.kn": kn, "contact.ks": kn * c.ks / c.kn if ks is None else ks,
            "contact.eta_n": eta_n, "contact.eta_s": eta_n * ratio.eta_s / ratio.eta_n}


def column_scene(col: Column, base: Scene | None = None) -> Scene:
    """The column's scene of the setup (`base`, None: the paper's) at the check's dt_crit
    (time.dt set by scene_at)."""
    d = physics(base).particles.diameter
    kn = map_kn(base)
    if col.mode == "bed":
        dry = small_bed(base, **DRY)
        scene = engine_equivalent(dry.replace(**_damped(col.zeta, 0.5 * dry.mass,
                                                        base=base)))
    else:
        probe = engine_equivalent(bed(base, **DRY, **_pressed(base)))
        m = probe.mass
        if col.mode == "ring":
            width = RING * d * (1.0 - SQUEEZE)
            # alternate start speeds, the ring's fastest mode, of a quarter of the
            # overlap's oscillation: the contacts never open while the step is stable
            omega = 2.0 * math.sqrt(kn / m)
            v0 = 0.25 * SQUEEZE * d * omega
            bodies = [dict(x=(k + 0.5) * width / RING, y=0.5 * d, vx=v0 * (-1) ** k)
                      for k in range(RING)]
            keys = {"run.gravity": 0.0, "contact.mu": 0.0,
                    **_damped(col.zeta, 0.5 * m, base=base)}
        else:
            width = 3.0 * d
            # 90 % of the static compression: the grain oscillates about its rest by a
            # tenth of it, so that even the leapfrog's transient overshoot near its limit
            # (about twice the amplitude at 0.98 dt_crit) keeps the contact closed; an
            # open contact re-closes as an impact, which at omega dt > sqrt(2) can gain
            # energy on a stable step: a different limit, not the check's
            sink = (1.0 - REST_OFFSET) * probe.weight / kn
            loose = dict(x=1.5 * d, y=1.5 * d - sink)
            keys = {"contact.mu": 0.0, **_damped(col.zeta, m, base=base)}
            if col.mode == "tangential":
                loose["omega"] = SPIN
                spin = m * (0.5 * d) ** 2 / probe.replace(
                    **{"particles.inertia": col.inertia}).inertia
                m_t = m / (1.0 + spin)
                keys = {"contact.mu": MU_STICK, **_damped(col.zeta, m, ks=kn, base=base)}
                keys["contact.eta_s"] = 2.0 * col.zeta * math.sqrt(m_t * kn)
            bodies = [dict(x=1.5 * d, y=0.5 * d, fixed=True), loose]
        scene = probe.with_bodies(bodies, **{"domain.width": width, "output.contacts": True,
                                             "time.dt": 1e-6, "time.duration": 1e-3,
                                             "output.every": 1e-3, **keys})
    if col.inertia != "n/a":
        scene = scene.replace(**{"particles.inertia": col.inertia})
    return scene


def law_of(scene: Scene, code: str) -> Scene:
    """The scene as `code` integrates it, for the check's prediction: LIGGGHTS spins every
    grain as a sphere (its equivalence row inertia)."""
    if code == liggghts.NAME and scene.particles.inertia != "sphere":
        return scene.replace(**{"particles.inertia": "sphere"})
    return scene


def predicted(scene: Scene, code: str = NATIVE):
    """(dt_crit, the limiting row's name) the check gives for `code`'s law."""
    _, worst = verdict(law_of(scene, code))
    return float(worst["dt_crit"]), f"{worst['kind']} {worst['mode']}"


def scene_at(col: Column, dt: float, base: Scene | None = None) -> Scene:
    """The column's scene at step dt; a scene of bodies runs EXPLICIT_STEPS of the check's
    dt_crit with a frame every EXPLICIT_EVERY of them, whatever dt."""
    base = column_scene(col) if base is None else base
    if base.explicit:
        dt_crit, _ = predicted(base)
        every = max(dt, EXPLICIT_EVERY * dt_crit)
        return base.replace(**{"time.dt": dt, "output.every": every,
                               "time.duration": max(EXPLICIT_STEPS * dt_crit, 2 * every)})
    return base.replace(**{"time.dt": dt})


def map_scene(col: Column, fraction: float, base: Scene | None = None) -> Scene:
    """The map's cell: the column's scene at dt = fraction x the check's dt_crit."""
    built = column_scene(col, base)
    return scene_at(col, fraction * predicted(built)[0], built)


def extreme_scenes(quick: bool, base: Scene | None = None) -> dict:
    """{name: (scene, settles)}: the paper's cases, or the scene's (its dt on the small
    bed, kn 100 times at its dt, its flow on the small bed; a scene of explicit bodies:
    its own bodies at its dt, and with kn 100 times, neither settling)."""
    out = {}
    sheared = {"time.duration": SHEARED["quick" if quick else "full"]}
    if base is not None and base.explicit:
        c = base.contact
        out["scene-dt"] = (base, False)
        out["kn-100x-dt"] = (base.replace(**{"contact.kn": 100 * c.kn,
                                             "contact.ks": 100 * c.ks}), False)
        return out
    still = small_bed(base, **STILL)
    if base is None:
        paper_dt = load_scene(scene_path("paper_table1_dt")).replace(**{"time.duration": 0.01})
        out["paper-dt-2e-5"] = (paper_dt, True)
        flows = {f"tau{tau:g}": {"fluid.shields": tau, "time.dt": 2e-6, **sheared}
                 for tau in (SHIELDS_QUICK if quick else SHIELDS_FULL)}
        stiff_name = "kn-100x-dt-1e-6"  # the paper's reference dt
    else:
        out["scene-dt"] = (still.replace(**{"time.dt": base.time.dt}), True)
        flows = {} if not base.flow_on or base.explicit else \
            {"scene-flow": {"time.dt": base.time.dt, **sheared}}
        stiff_name = "kn-100x-dt"
    c = physics(base).contact
    stiff = still.replace(**{"contact.kn": 100 * c.kn, "contact.ks": 100 * c.ks})
    out[stiff_name] = (stiff.replace(**{"time.dt": physics(base).time.dt}), True)
    if not quick:
        dt_crit = float(verdict(stiff)[1]["dt_crit"])
        out["kn-100x-dt-0.5crit"] = (stiff.replace(**{"time.dt": 0.5 * dt_crit}), True)
    for name, keys in flows.items():
        out[name] = (small_bed(base, **keys), False)
    return out


def columns(quick: bool) -> tuple:
    return COLUMNS_QUICK if quick else COLUMNS_FULL


def scenes(quick: bool, base: Scene | None = None) -> dict:
    """{name: (scene, settles, column, fraction)} of the map and the setup's cases."""
    out = {}
    for col in columns(quick):
        built = column_scene(col, base)
        for fraction in (FRACTIONS_QUICK if quick else FRACTIONS_FULL):
            out[f"{col.name}-dt{fraction:g}crit"] = (
                scene_at(col, fraction * predicted(built)[0], built), True, col, fraction)
    for name, (scene, settles) in extreme_scenes(quick, base).items():
        out[name] = (scene, settles, None, None)
    return out


def boundary_columns(quick: bool) -> tuple:
    """The columns whose boundary a configuration bisects."""
    return BOUNDARY_QUICK if quick else COLUMNS_FULL


def boundary_name(col: Column) -> str:
    return f"boundary-{col.name}"


def cases(quick: bool = False, base: Scene | None = None) -> list[str]:
    """The map's cells, the setup's cases and the boundaries (each a target of its own:
    naming a cell runs no bisection)."""
    return list(scenes(quick, base)) + [boundary_name(c) for c in boundary_columns(quick)]


# -- the boundary -----------------------------------------------------------------------
class Bisection:
    """The observed critical step of one column in one code: from the check's prediction,
    steps of (1 + tol) growing geometrically (each twice the last, in log dt) until a
    stable and an unstable run bracket the limit, then halving the bracket (in log dt)
    until hi / lo <= 1 + tol. tell() takes each run's outcome (observe): stable is
    stable; blew-up, or inaccurate (a scene that should come to rest still moving: past
    the limit its contacts may open and rattle on below the blow-up bounds), unstable; a
    time-out leaves the boundary undecided, any other end failed. Stable below and
    unstable above is assumed, and checked: a stable run above an unstable one (or the
    reverse) is "non-monotone"."""

    def __init__(self, predicted: float, tol: float = TOL, max_runs: int = MAX_RUNS):
        self.predicted, self.tol, self.max_runs = predicted, tol, max_runs
        self.lo = self.hi = None
        self.factor = 1.0 + tol
        self.runs = []  # (dt, kind, evidence)
        self.status = "running"
        self.evidence = ""  # what the run at hi showed

    def next(self) -> float | None:
        """The step to run next; None once the boundary is decided one way or another."""
        if self.status != "running":
            return None
        if self.lo is None and self.hi is None:
            return self.predicted
        if self.hi is None:
            return self.lo * self.factor
        if self.lo is None:
            return self.hi / self.factor
        return math.sqrt(self.lo * self.hi)

    def tell(self, dt: float, kind: str, evidence: str = ""):
        self.runs.append((dt, kind, evidence))
        if kind == "timed-out":
            self.status = "undecided"
        elif kind in ("finished", "stable"):
            if self.hi is not None and dt >= self.hi:
                self.status = "non-monotone"
            self.lo = dt if self.lo is None else max(self.lo, dt)
            if self.hi is None:
                self.factor *= self.factor
        elif kind in ("blew-up", "inaccurate"):
            if self.lo is not None and dt <= self.lo:
                self.status = "non-monotone"
            if self.hi is None or dt < self.hi:
                self.hi, self.evidence = dt, evidence
            if self.lo is None:
                self.factor *= self.factor
        else:
            self.status = "failed"
        if self.status != "running":
            return
        if self.lo is not None and self.hi is not None and self.hi / self.lo <= 1 + self.tol:
            self.status = "located"
        elif len(self.runs) >= self.max_runs:
            self.status = "unbracketed"

    @property
    def observed(self) -> float:
        """The geometric middle of the final bracket (NaN until located)."""
        return math.sqrt(self.lo * self.hi) if self.status == "located" else math.nan

    def row(self) -> dict:
        obs = self.observed
        return dict(predicted=self.predicted, observed=obs, lo=self.lo, hi=self.hi,
                    ratio=obs / self.predicted, runs=len(self.runs), bisection=self.status,
                    evidence=self.evidence)


def locate(kind_at, predicted: float, tol: float = TOL, max_runs: int = MAX_RUNS):
    """Bisection of one predicate kind_at(dt) -> kind (one run at a time)."""
    b = Bisection(predicted, tol, max_runs)
    while (dt := b.next()) is not None:
        b.tell(dt, *_kind_and_evidence(kind_at(dt)))
    return b


def _kind_and_evidence(answer):
    return answer if isinstance(answer, tuple) else (answer, "")


def boundaries(ctx, cols) -> pd.DataFrame:
    """Bisect every column in every code, all bisections advancing a run each per round
    (the engines' runs of a round in parallel)."""
    bases = {col: column_scene(col, ctx.base) for col in cols}
    work = {}
    for col in cols:
        for code in ctx.codes:
            dt_crit, row = predicted(bases[col], code)
            work[col, code] = (Bisection(dt_crit), row)
    while True:
        jobs, asked = [], {}
        for (col, code), (b, _) in work.items():
            dt = b.next()
            if dt is None:
                continue
            scene = scene_at(col, dt, bases[col])
            name = f"{boundary_name(col)}-{code}-{len(b.runs) + 1}"
            asked[name, code] = (b, dt)
            jobs += ctx.jobs(name, scene, codes=[code], force=True,
                             timeout=time_limit(scene))
        if not jobs:
            break
        outcomes = ctx.run(jobs)
        for key, (b, dt) in asked.items():
            o = outcomes[key]
            kind, evidence, _ = observe(o, True)
            if kind in ("failed", "timed-out"):
                _failed_run(ctx, o)
            b.tell(dt, kind, evidence)
    rows = []
    for (col, code), (b, row) in work.items():
        r = b.row()
        shortfall = max(0.0, r["predicted"] / r["observed"] - 1.0) \
            if r["bisection"] == "located" else None
        if shortfall is not None:
            agreement = "unsafe" if shortfall > TOL else \
                "conservative" if r["ratio"] > 1 + TOL else "agree"
        elif r["bisection"] == "unbracketed":
            # every run blew up down to far below the prediction, or none up to far above
            agreement = "unsafe" if b.lo is None else "conservative"
        else:
            agreement = "undecided"
        rows.append(dict(column=col.name, mode=col.mode, zeta=col.zeta, inertia=col.inertia,
                         code=code, kn=map_kn(ctx.base), limiting_mode=row, **r,
                         agreement=agreement,
                         status="fail" if agreement == "unsafe" else "pass"))
        if shortfall is not None:
            _boundary_record(ctx, col, code, bases[col], r, shortfall, row)
    return pd.DataFrame(rows)


def _boundary_record(ctx, col: Column, code: str, scene: Scene, r: dict, shortfall: float,
                     row: str):
    """The boundary as a record: fails where the check passes a step that blew up (the
    observed limit below the prediction by more than the bisection's TOL)."""
    ctx.records.append(dict(
        suite=ctx.suite, test="boundary", case=col.name, quantity="critical dt", code=code,
        value=r["observed"], reference=r["predicted"], reference_kind="check", unit="s",
        law="own", dt=r["observed"], scene_hash=law_of(scene, code).hash,
        note=f"observed / predicted {r['ratio']:.4g} ({row} mode), bracket {r['lo']:.4g}-"
             f"{r['hi']:.4g} s in {r['runs']} runs; fails only below the prediction",
        error=shortfall, tolerance=TOL, tolerance_name=None, error_kind="relative",
        status="fail" if shortfall > TOL else "pass", explained_by=[], rows_detail=[],
        dt_error=None))


def _failed_run(ctx, o):
    """A run that failed or timed out fails the suite unless it is allowed (the lead's
    generic record, Context.failed_run)."""
    record = getattr(ctx, "failed_run", None)
    if record is not None:
        record(o)


# -- the map ----------------------------------------------------------------------------
def overlap_bound(scene: Scene, v_max: float) -> float:
    """Deepest overlap a resolved contact can reach: two grains approaching at up to
    2 v_max (m* <= m) store at most 1/2 m (2 v_max)^2 = 1/2 kn delta^2, on top of a
    static load no larger than the weight of every loose grain."""
    kn = scene.contact.kn
    return 2.0 * v_max * math.sqrt(scene.mass / kn) + scene.n_loose * scene.weight / kn


def observe(o, settles: bool) -> tuple[str, str, dict]:
    """(observed, reason, measured values) of one run (see the module's docstring)."""
    kind, evidence = classify(o)
    if kind == "blew-up":
        return "blew-up", evidence, {}
    if kind != "finished":
        return kind, evidence, {}
    scene, energy, contacts = o.scene, o.result.energy, o.result.contacts
    v_max = float(energy["vmax"].max())
    deepest = float(contacts["overlap"].max()) if len(contacts) else 0.0
    bound = overlap_bound(scene, v_max)
    values = dict(v_max=v_max, overlap_max=deepest, overlap_bound=bound)
    if settles:
        # a bed after its packing; a scene of bodies over its last fifth
        t_end = float(energy["t"].max())
        quiet = energy["t"] >= (0.8 * t_end if scene.explicit else 0.0)
        v_end = float(energy.loc[quiet, "vmax"].max())
        values["v_quiet"] = v_end
        if not v_end < REST_SPEED:
            return "inaccurate", f"not at rest: {v_end:.3g} m/s after settling", values
    # a scene of bodies is loaded from its start and its top speed is sampled every
    # EXPLICIT_EVERY steps, where the bound needs the speed of an approach
    if deepest > bound and not scene.explicit:
        return "inaccurate", f"overlap {deepest:.3g} m beyond the energy bound " \
                             f"{bound:.3g} m", values
    return "stable", "", values


def agreement(predicted_stable: bool, observed: str) -> str:
    if observed in ("timed-out", "refused"):
        return "undecided"
    if observed == "failed":
        return "failed"
    if predicted_stable:
        return "agree" if observed == "stable" else "unsafe"
    return "conservative" if observed == "stable" else "agree"


def time_limit(scene: Scene) -> float | None:
    """An engine's time limit for a step the check calls unstable: an engine slowed down
    by a diverged state is stopped at three times what the run would cost, from its steps
    and grains at the engines' slowest measured costs (ENGINE_STEP_S a step,
    ENGINE_UPDATE_S a particle-step, ENGINE_START_S to start), and at ENGINE_MIN_LIMIT_S
    at the soonest."""
    if verdict(scene)[0]:
        return None
    packing = 0.0 if scene.explicit else scene.time.packing
    steps = (packing + scene.time.duration) / scene.time.dt
    cost = ENGINE_START_S + steps * (ENGINE_STEP_S + ENGINE_UPDATE_S * scene.n_particles)
    return max(ENGINE_MIN_LIMIT_S, 3.0 * cost)


def run(ctx, cases=None):
    planned_scenes = {n: v for n, v in scenes(ctx.quick, ctx.base).items()
                      if not cases or n in cases}
    outcomes = ctx.run([j for n, (s, *_) in planned_scenes.items()
                        for j in ctx.jobs(n, s, force=True, timeout=time_limit(s))])
    for name, (scene, settles, col, fraction) in planned_scenes.items():
        for code in ctx.codes:
            o = outcomes[name, code]
            dt_crit, row = predicted(scene, code)
            ok = not scene.time.dt > dt_crit
            observed, reason, values = observe(o, settles)
            agree = agreement(ok, observed)
            if observed in ("failed", "timed-out"):
                _failed_run(ctx, o)
            failed = observed in ("failed", "timed-out") and \
                not allowed_failure(NAME, name, code)
            ctx.cell(case=name, code=code, column=col.name if col else None,
                     mode=col.mode if col else None, zeta=col.zeta if col else None,
                     inertia=col.inertia if col else None, kn=scene.contact.kn,
                     dt=scene.time.dt, dt_crit=dt_crit, dt_over_crit=scene.time.dt / dt_crit,
                     limiting_mode=row, fraction=fraction,
                     predicted="stable" if ok else "unstable", observed=observed,
                     reason=reason, agreement=agree,
                     status="fail" if agree == "unsafe" or failed else "pass",
                     wall_s=o.wall_s, **values)
    cells = pd.DataFrame([c for c in ctx.cells if c["suite"] == NAME])
    ctx.table("cells", cells)
    cols = [c for c in boundary_columns(ctx.quick) if not cases or boundary_name(c) in cases]
    boundary = boundaries(ctx, cols) if cols else pd.DataFrame()
    if len(boundary):
        ctx.table("boundary", boundary)
    figures.stiffness(ctx, cells, boundary)
