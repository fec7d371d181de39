"""Critical time steps, damping ratios, restitution and contact duration (docs/model.md,
"Time step and stability").

For a linear spring-dashpot of reduced mass m*, omega_0 = sqrt(kn/m*),
zeta = eta_n / (2 sqrt(m* kn)), and the leapfrog scheme is stable for
omega_0 dt <= 2 (sqrt(1 + zeta^2) - zeta). A pair of free grains is not the worst
case: in a packed bed a grain has several contacts and rotates, so the highest
frequency is found from the lattice itself (`bed_omega_max`), the eigenvalues of
M^-1 K of the hexagonal packing the bed settles into, with normal and tangential
springs and the spin of each grain.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import pandas as pd

from .placement import initial_bodies
from .constants import A2, NEZU_U, OVERLAP_LIMIT, SPEED_FACTOR, SPEED_FLOOR, TURBULENT_SIGMAS
from .geometry import close_pairs
from .scene import Scene

LATTICE_MAX = 12  # columns and layers of the lattice the bed mode is computed on
DENSE_MAX = 400  # loose grains up to which the bodies' highest mode is an exact eigenvalue
TOUCH_TOLERANCE = 1e-6  # d: bodies this close to touching count as in contact


def _leapfrog_limit(omega, zeta):
    return 2.0 / omega * (math.sqrt(1.0 + zeta * zeta) - zeta)


def restitution(zeta, rule="paper"):
    """Normal restitution of a linear spring-dashpot impact.
    "paper": the contact lasts until the overlap closes, e = exp(-zeta pi / sqrt(1-zeta^2));
    "clip": the total force is clipped at zero, and the grain leaves when it vanishes."""
    if zeta >= 1.0:
        return 0.0
    root = math.sqrt(1.0 - zeta * zeta)
    if rule == "paper":
        return math.exp(-zeta * math.pi / root)
    phase = _clip_phase(zeta)  # omega_d t* at which k x + eta v = 0
    return math.exp(-zeta * phase / root) * abs(math.cos(phase) - zeta / root * math.sin(phase))


def _clip_phase(zeta):
    root = math.sqrt(1.0 - zeta * zeta)
    return math.pi - math.atan2(2.0 * zeta * root, 1.0 - 2.0 * zeta * zeta)


def contact_duration(omega, zeta, rule="paper"):
    """Time from touch to separation for a linear spring-dashpot impact."""
    if zeta >= 1.0:
        return math.inf
    root = math.sqrt(1.0 - zeta * zeta)
    omega_d = omega * root
    if rule == "paper":
        return math.pi / omega_d
    phase = _clip_phase(zeta)
    t_star = phase / omega_d
    # after t* the grain flies free: x(t*) / |v(t*)| more until the surfaces part
    x = math.sin(phase)
    v = abs(omega_d * math.cos(phase) - zeta * omega * math.sin(phase))
    return t_star + x / v


def _lattice(columns, layers, d):
    """Hexagonal packing resting on a fixed row: positions, fixed flags, periodic width."""
    xs, ys, fixed = [], [], []
    for row in range(layers + 1):
        n = columns - 1 if row == layers else columns
        for c in range(n):
            xs.append((c + 0.5 * (row % 2)) * d)
            ys.append(row * d * math.sqrt(3.0) / 2.0)
            fixed.append(row == 0)
    return np.array(xs), np.array(ys), np.array(fixed), columns * d


def _contact_rows(x, y, fixed, width, d, scene):
    """The contact stiffness K = sum_p k_p b_p b_p^T over the loose grains' translations
    and spins (3 per grain, scaled by M^-1/2): for each touching pair (not both fixed) a
    normal row and a tangential row b_p, as sparse entries. Returns (row, column, value
    of each entry; k_p and eta_p of each row; number of columns)."""
    touching = close_pairs(x, y, width, d * (1.0 + TOUCH_TOLERANCE))
    touching = touching[~(fixed[touching[:, 0]] & fixed[touching[:, 1]])]
    loose = np.flatnonzero(~fixed)
    dof = np.full(x.size, -1)
    dof[loose] = 3 * np.arange(loose.size)
    i, j = touching[:, 0], touching[:, 1]
    dx = x[j] - x[i]
    dx -= width * np.round(dx / width)
    dist = np.hypot(dx, y[j] - y[i])
    nx, ny = dx / dist, (y[j] - y[i]) / dist
    npair, pair = len(i), np.arange(len(i))
    r_t, r_r = 1.0 / math.sqrt(scene.mass), 1.0 / math.sqrt(scene.inertia)
    entries = []
    for grain, sign in ((i, 1.0), (j, -1.0)):  # the normal moves i by n, j by -n
        own = dof[grain] >= 0
        q, g = pair[own], dof[grain[own]]
        entries += [(q, g, sign * nx[own] * r_t), (q, g + 1, sign * ny[own] * r_t),
                    # the tangential spring: the contact point slides by +-t and r per spin
                    (q + npair, g, -sign * ny[own] * r_t), (q + npair, g + 1, sign * nx[own] * r_t),
                    (q + npair, g + 2, np.full(q.size, 0.5 * d * r_r))]
    row, col, val = (np.concatenate(parts) for parts in zip(*entries)) if entries else \
        (np.zeros(0, int), np.zeros(0, int), np.zeros(0))
    friction = scene.friction_on
    stiff = np.repeat([scene.contact.kn, scene.contact.ks if friction else 0.0], npair)
    damping = np.repeat([scene.contact.eta_n, scene.contact.eta_s if friction else 0.0], npair)
    return row, col, val, stiff, damping, 3 * loose.size


def highest_mode(x, y, fixed, width, scene):
    """The highest mode of the grains' contact network as placed: (omega, zeta, exact).
    omega^2 is the largest eigenvalue of A = M^-1/2 K M^-1/2 and zeta the damping ratio
    of its eigenvector v, v^T M^-1/2 C M^-1/2 v / (2 omega), with C the dashpots of the
    same rows. Beyond DENSE_MAX loose grains, the Gershgorin bound of the eigenvalues (a
    safe upper bound) and the largest damping ratio of one row alone at it."""
    row, col, val, stiff, damping, ncol = _contact_rows(
        np.asarray(x, float), np.asarray(y, float), np.asarray(fixed, bool), width,
        scene.particles.diameter, scene)
    if not row.size:
        return 0.0, 0.0, True
    if ncol <= 3 * DENSE_MAX:
        b = np.zeros((stiff.size, ncol))
        b[row, col] = val
        values, vectors = np.linalg.eigh((b.T * stiff) @ b)
        omega = math.sqrt(max(values[-1], 0.0))
        along = b @ vectors[:, -1]
        return omega, float(damping @ along**2) / (2.0 * max(omega, 1e-300)), True
    # |A_ij| <= sum_p k_p |b_pi| |b_pj|: the row sums of that bound every eigenvalue
    norm1 = np.bincount(row, np.abs(val), stiff.size)
    omega = math.sqrt(np.bincount(col, stiff[row] * np.abs(val) * norm1[row], ncol).max())
    norm2 = np.bincount(row, val**2, stiff.size)
    return omega, float((damping * norm2).max()) / (2.0 * omega), False


def bed_mode(scene: Scene):
    """(omega, zeta) of the packed bed's highest mode: on the hexagonal lattice a bed of
    this width packs into (at most LATTICE_MAX columns and layers), on its fixed row."""
    d = scene.particles.diameter
    cols = min(scene.bed.columns, LATTICE_MAX)
    x, y, fixed, width = _lattice(cols, min(scene.bed.layers, LATTICE_MAX), d)
    return highest_mode(x, y, fixed, width, scene)[:2]


def drag_relaxation(scene: Scene) -> float:
    """m / (dF/du_r) at the largest slip the flow offers, |u_r| = U(h) (eqs. 1, 4)."""
    from .flow import log_law

    d, fl = scene.particles.diameter, scene.fluid
    u_top = float(log_law(fl.depth, scene.shear_velocity, fl.ks_over_d * d))
    slope = 0.5 * fl.density * A2 * d * d * (2.0 * fl.cd_inf * u_top + 24.0 * fl.viscosity / d)
    return scene.mass / slope if slope > 0 else math.inf


# deepest overlap (m), squared speed (m2/s2), lowest elevation (m): the field order of the
# kernel's Bounds structure, so that the native model passes these on unchanged
BlowUpBounds = namedtuple("BlowUpBounds", "overlap speed2 floor")


def blow_up_bounds(scene: Scene, bodies=None) -> BlowUpBounds:
    """The blow-up bounds of a run of `scene` (docs/model.md, "Blow-up detection"): an
    overlap beyond OVERLAP_LIMIT d, a speed beyond SPEED_FACTOR x the largest of
    SPEED_FLOOR, the start speeds and U(h) + TURBULENT_SIGMAS s_u, a grain below the fixed
    row. From the scene and its start (bodies: bedload.placement.initial_bodies, found here
    when not given), so that any code's frames can be held to the native model's bounds
    without building the model."""
    from .flow import log_law

    b = initial_bodies(scene) if bodies is None else bodies
    d = scene.particles.diameter
    speeds = [SPEED_FLOOR, float(np.hypot(b.vx, b.vy).max(initial=0.0))]
    if scene.fluid_on:
        u_top = float(log_law(scene.fluid.depth, scene.shear_velocity,
                              scene.fluid.ks_over_d * d))
        speeds.append(u_top + TURBULENT_SIGMAS * NEZU_U * scene.shear_velocity)
    floor = (b.y[b.fixed].min() - d) if b.fixed.any() else -np.inf
    return BlowUpBounds(overlap=OVERLAP_LIMIT * d, speed2=(SPEED_FACTOR * max(speeds)) ** 2,
                        floor=floor)


COLUMNS = ("kind", "mode", "m_star", "omega", "dt_crit", "omega_dt", "zeta", "e", "t_contact",
           "stable", "note")


def stability(scene: Scene) -> pd.DataFrame:
    """One row per mode the scene can have: the normal and tangential-rotational modes
    of a free pair and of a grain on a fixed grain, the highest mode of the packed bed
    (bed scenes) or of the bodies as placed (explicit scenes), and the drag; columns
    COLUMNS. A mode the scene cannot have is a row with no dt_crit, saying why."""
    c, dt, m = scene.contact, scene.time.dt, scene.mass
    rows = []

    def add(kind, mode, m_star=math.nan, omega=math.nan, zeta=math.nan, e=math.nan,
            t_c=math.nan, dt_crit=math.nan, note=""):
        rows.append(dict(kind=kind, mode=mode, m_star=m_star, omega=omega, dt_crit=dt_crit,
                         omega_dt=omega * dt, zeta=zeta, e=e, t_contact=t_c,
                         stable=not dt > dt_crit, note=note))

    bodies = initial_bodies(scene)
    n_loose = int((~bodies.fixed).sum())
    absent = {"pair": "fewer than two loose grains" if n_loose < 2 else "",
              "fixed": "no fixed grain" if not bodies.fixed.any() else ""}
    # m r^2 / I: how much easier the contact point slides when the grains may also spin
    spin = m * (0.5 * scene.particles.diameter) ** 2 / scene.inertia
    for kind, m_star in (("pair", 0.5 * m), ("fixed", m)):
        if absent[kind]:
            add(kind, "normal", note=f"left out: {absent[kind]}")
            continue
        omega = math.sqrt(c.kn / m_star)
        zeta = c.eta_n / (2.0 * math.sqrt(m_star * c.kn))
        add(kind, "normal", m_star, omega, zeta, restitution(zeta, c.normal_rule),
            contact_duration(omega, zeta, c.normal_rule), _leapfrog_limit(omega, zeta))
        if not (scene.friction_on and c.ks > 0):
            add(kind, "tangential", note="left out: no tangential spring (mu = 0 or ks = 0)")
            continue
        # d(v_t)/dt = -f_s (1 + m r^2/I) / m*: the spring and dashpot of a reduced mass
        m_t = m_star / (1.0 + spin)
        omega = math.sqrt(c.ks / m_t)
        zeta = c.eta_s / (2.0 * math.sqrt(m_t * c.ks))
        add(kind, "tangential", m_t, omega, zeta, dt_crit=_leapfrog_limit(omega, zeta))
    if scene.explicit:
        omega, zeta, exact = highest_mode(bodies.x, bodies.y, bodies.fixed, scene.width, scene)
        if omega > 0:
            add("bodies", "network", c.kn / omega**2, omega, zeta,
                dt_crit=_leapfrog_limit(omega, zeta),
                note="" if exact else f"Gershgorin bound (over {DENSE_MAX} loose grains)")
        else:
            add("bodies", "network", note="left out: no bodies touch at the start")
    else:
        omega, zeta = bed_mode(scene)
        add("bed", "lattice", c.kn / omega**2, omega, zeta, dt_crit=_leapfrog_limit(omega, zeta))
    if scene.fluid_on:
        tau = drag_relaxation(scene)
        add("drag", "relaxation", m, 1.0 / tau, t_c=tau, dt_crit=2.0 * tau)
    return pd.DataFrame(rows, columns=COLUMNS)


def verdict(scene: Scene):
    """(stable, limiting row): the row of the smallest dt_crit, None where no mode
    limits the step."""
    table = stability(scene).dropna(subset=["dt_crit"])
    if table.empty:
        return True, None
    worst = table.loc[table["dt_crit"].idxmin()]
    return bool(worst["stable"]), worst


def describe(worst) -> str:
    """The limit a verdict found, as text: "dt_crit = 3.65e-06 s (bed lattice mode)"."""
    if worst is None:
        return "no mode limits the step"
    return f"dt_crit = {worst['dt_crit']:.3g} s ({worst['kind']} {worst['mode']} mode)"


def require_stable(scene: Scene, force: bool = False, native: bool = False) -> bool:
    """What every code does before a run: refuse what it does not run yet (
    Scene.check_runnable; `native`: the native model, which runs every scene), and a dt
    past the limit unless forced. Returns True where the run goes ahead forced past the
    limit."""
    from .errors import UnstableError

    scene.check_runnable(native)
    ok, worst = verdict(scene)
    if not ok and not force:
        raise UnstableError(f"time.dt = {scene.time.dt:g} s is past {describe(worst)}; use a "
                            f"smaller time.dt or --force")
    return not ok
