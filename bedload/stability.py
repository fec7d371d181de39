"""Critical time steps, damping ratios, restitution and contact duration (DESIGN.md 4.3).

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

import numpy as np
import pandas as pd

from .constants import A2
from .scene import Scene

LATTICE_MAX = 12  # columns and layers of the lattice the bed mode is computed on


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


def bed_omega_max(scene: Scene) -> float:
    """Highest angular frequency of the packed bed: sqrt of the largest eigenvalue of
    M^-1/2 K M^-1/2 over the translations and spins of the loose grains."""
    d = scene.particles.diameter
    cols = min(scene.bed.columns, LATTICE_MAX)
    x, y, fixed, width = _lattice(cols, min(scene.bed.layers, LATTICE_MAX), d)
    loose = np.flatnonzero(~fixed)
    dof = {g: 3 * k for k, g in enumerate(loose)}
    K = np.zeros((3 * loose.size, 3 * loose.size))
    ks = scene.contact.ks if scene.friction_on else 0.0
    r = 0.5 * d
    for i in range(x.size):
        for j in range(i + 1, x.size):
            dx = (x[j] - x[i] + 0.5 * width) % width - 0.5 * width
            dy = y[j] - y[i]
            if math.hypot(dx, dy) > d * (1 + 1e-9) or (fixed[i] and fixed[j]):
                continue
            n = np.array([dx, dy]) / math.hypot(dx, dy)
            t = np.array([-n[1], n[0]])
            for stiff, vec_i, vec_j in ((scene.contact.kn, [*n, 0.0], [*-n, 0.0]),
                                        (ks, [*t, r], [*-t, r])):
                b = np.zeros(K.shape[0])
                if not fixed[i]:
                    b[dof[i]:dof[i] + 3] = vec_i
                if not fixed[j]:
                    b[dof[j]:dof[j] + 3] = vec_j
                K += stiff * np.outer(b, b)
    inv_sqrt_m = np.tile([1.0 / math.sqrt(scene.mass)] * 2 + [1.0 / math.sqrt(scene.inertia)],
                         loose.size)
    A = K * np.outer(inv_sqrt_m, inv_sqrt_m)
    return math.sqrt(max(np.linalg.eigvalsh(A).max(), 0.0))


def drag_relaxation(scene: Scene) -> float:
    """m / (dF/du_r) at the largest slip the flow offers, |u_r| = U(h) (eqs. 1, 4)."""
    from .flow import log_law

    d, fl = scene.particles.diameter, scene.fluid
    u_top = float(log_law(fl.depth, scene.shear_velocity, fl.ks_over_d * d))
    slope = 0.5 * fl.density * A2 * d * d * (2.0 * fl.cd_inf * u_top + 24.0 * fl.viscosity / d)
    return scene.mass / slope if slope > 0 else math.inf


def stability(scene: Scene) -> pd.DataFrame:
    """One row per contact kind (pair, fixed, bed) and for the drag: m*, omega, dt_crit,
    omega*dt, zeta, e, contact duration, stable."""
    c, dt, m = scene.contact, scene.time.dt, scene.mass
    rows = []

    def add(kind, m_star, omega, zeta, e, t_c, dt_crit):
        rows.append(dict(kind=kind, m_star=m_star, omega=omega, dt_crit=dt_crit,
                         omega_dt=omega * dt, zeta=zeta, e=e, t_contact=t_c,
                         stable=dt <= dt_crit))

    kinds = [("pair", 0.5 * m), ("fixed", m)]
    for kind, m_star in kinds:
        omega = math.sqrt(c.kn / m_star)
        zeta = c.eta_n / (2.0 * math.sqrt(m_star * c.kn))
        add(kind, m_star, omega, zeta, restitution(zeta, c.normal_rule),
            contact_duration(omega, zeta, c.normal_rule), _leapfrog_limit(omega, zeta))
    if not scene.explicit:
        omega = bed_omega_max(scene)
        m_eff = c.kn / omega**2
        zeta = c.eta_n / (2.0 * math.sqrt(m_eff * c.kn))
        add("bed", m_eff, omega, zeta, math.nan, math.nan, _leapfrog_limit(omega, zeta))
    if scene.fluid_on:
        tau = drag_relaxation(scene)
        add("drag", m, 1.0 / tau, math.nan, math.nan, tau, 2.0 * tau)
    return pd.DataFrame(rows)


def verdict(scene: Scene):
    """(stable, limiting row) for the scene's dt."""
    table = stability(scene)
    worst = table.loc[table["dt_crit"].idxmin()]
    return bool(worst["stable"]), worst


def require_stable(scene: Scene, force: bool = False) -> bool:
    """What every engine does before a run: refuse a dt past the limit unless forced.
    Returns True where the run goes ahead forced past the limit."""
    from .errors import UnstableError

    ok, worst = verdict(scene)
    if not ok and not force:
        raise UnstableError(
            f"time.dt = {scene.time.dt:g} s is past the critical step {worst['dt_crit']:.3g} s "
            f"of the {worst['kind']} mode; use a smaller time.dt or --force")
    return not ok
