"""Contact law against analytic solutions (eqs. 5-13; docs/model.md, "Contacts").

Gravity, fluid and turbulence are off, so between contacts the grains fly straight
and every change of velocity is the contact's.

* Normal impact of a linear spring-dashpot: restitution and contact duration against
  the closed forms (stability.restitution, stability.contact_duration), for the
  "paper" and the "clip" normal rule, for a free pair and a grain on a fixed grain,
  with the error falling at first order in dt.
* Oblique impact: Coulomb slip throughout gives tangential / normal impulse = mu;
  a near-normal impact sticks and stays below it. Without damping and slip the
  tangential spring is an oscillator of omega_t^2 = ks (1 + 1/K^2) / m* for the
  contact's pi / omega_n, so the contact point's tangential speed leaves at
  cos(pi omega_t / omega_n) of its arrival; a new contact's tangential spring starts
  from the part of the step in contact, so that result carries no bias in dt.
* With no damping and no friction a multi-body collision sequence conserves energy,
  and momentum where no fixed grain takes part.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedload.stability import contact_duration, restitution
from support.formulas import order_of
from support.results import frames_of
from support.scenes import D, explicit_scene

DTS = (4e-7, 2e-7, 1e-7)  # s; Table 1 contacts last about 1e-5 s
PHASES = (np.arange(8) + 0.5) / 8  # where in a step the surfaces first touch
V_APPROACH = 0.2  # m/s
N_FREE = 10  # free steps before the touch


def head_on(run_scene, dt, rule, target, eta_n, phase):
    """One head-on impact along x. Returns (e, t_contact from the free flights,
    t_contact from the frames that hold the contact, scene)."""
    v = V_APPROACH
    gap0 = v * dt * (N_FREE + phase)  # the surfaces touch `phase` into step N_FREE + 1
    x0 = 0.01
    if target == "fixed":
        bodies = [dict(x=x0, y=0.01, fixed=True), dict(x=x0 + D + gap0, y=0.01, vx=-v)]
    else:
        bodies = [dict(x=x0, y=0.01, vx=0.5 * v), dict(x=x0 + D + gap0, y=0.01, vx=-0.5 * v)]
    probe = explicit_scene(bodies, **{"contact.eta_n": eta_n, "contact.normal_rule": rule})
    m_star = probe.mass if target == "fixed" else 0.5 * probe.mass
    omega = math.sqrt(probe.contact.kn / m_star)
    zeta = eta_n / (2.0 * math.sqrt(m_star * probe.contact.kn))
    t_c = contact_duration(omega, zeta, rule)
    duration = gap0 / v + 1.5 * t_c + 20 * dt
    scene = probe.replace(**{"time.dt": dt, "time.duration": duration, "output.every": dt})
    res = run_scene(scene)
    a, b = frames_of(res, 0), frames_of(res, 1)
    assert a["ncontact"].iloc[-1] == 0, "the grains are still in contact at the end"
    v_sep = b["vx"].iloc[-1] - a["vx"].iloc[-1]
    gap_end = b["x_unwrapped"].iloc[-1] - a["x_unwrapped"].iloc[-1] - D
    assert v_sep > 0 and gap_end > 0
    # free flight is exact in the leapfrog: extrapolate both flights to zero gap
    t_touch = gap0 / v
    t_part = b["t"].iloc[-1] - gap_end / v_sep
    t_frames = dt * int((b["ncontact"] > 0).sum())
    return v_sep / v, t_part - t_touch, t_frames, dict(omega=omega, zeta=zeta, t_c=t_c)


@pytest.mark.parametrize("eta_n", [0.4, 8.0], ids=["table1", "zeta0.1"])
@pytest.mark.parametrize("target", ["pair", "fixed"])
@pytest.mark.parametrize("rule", ["paper", "clip"])
def test_normal_impact_restitution_and_duration(run_scene, rule, target, eta_n):
    rms_e, rms_t = [], []
    for dt in DTS:
        err_e, err_t = [], []
        for phase in PHASES:
            e, t_meas, t_frames, ref = head_on(run_scene, dt, rule, target, eta_n, phase)
            e_ref = restitution(ref["zeta"], rule)
            err_e.append(e / e_ref - 1.0)
            err_t.append(t_meas / ref["t_c"] - 1.0)
            # the frames that hold the contact span the duration to within a step or two
            assert abs(t_frames - ref["t_c"]) <= 2.0 * dt
        rms_e.append(math.sqrt(np.mean(np.square(err_e))))
        rms_t.append(math.sqrt(np.mean(np.square(err_t))))
    order_e, order_t = order_of(DTS, rms_e), order_of(DTS, rms_t)
    print(f"\n[{rule} {target} eta_n={eta_n} zeta={ref['zeta']:.4f} e={e_ref:.5f} "
          f"t_c={ref['t_c']:.4e}] rms rel. error of e at dt={DTS}: "
          + ", ".join(f"{x:.2e}" for x in rms_e) + f" (order {order_e:.2f}); of t_c: "
          + ", ".join(f"{x:.2e}" for x in rms_t) + f" (order {order_t:.2f})")
    assert order_e >= 0.9
    assert order_t >= 0.9
    assert rms_e[-1] < 5e-3 and rms_t[-1] < 5e-3
    if eta_n > 1.0:
        # the two rules differ by far more than the error at zeta ~ 0.1: the test
        # tells them apart
        z = ref["zeta"]
        assert abs(restitution(z, "clip") - restitution(z, "paper")) > 5 * rms_e[-1] * e_ref


def oblique(run_scene, vt_over_vn, vn=0.1, dt=1e-7, theta=math.radians(60.0), mu=0.5):
    """A grain strikes a fixed grain at normal speed vn and tangential speed
    vt_over_vn * vn. Returns (|J_t| / J_n, J_t, final spin, scene)."""
    fixed = np.array([0.02, 0.01])
    n0 = np.array([math.cos(theta), math.sin(theta)])  # from the fixed grain to the grain
    t0 = np.array([-n0[1], n0[0]])
    v0 = -vn * n0 + vt_over_vn * vn * t0
    t_pre = (N_FREE + 0.5) * dt
    p0 = fixed + D * n0 - v0 * t_pre
    bodies = [dict(x=fixed[0], y=fixed[1], fixed=True),
              dict(x=p0[0], y=p0[1], vx=v0[0], vy=v0[1])]
    scene = explicit_scene(bodies, **{"contact.mu": mu, "time.dt": dt,
                                      "time.duration": t_pre + 3e-5, "output.every": dt})
    res = run_scene(scene)
    g = frames_of(res, 1)
    assert g["ncontact"].iloc[-1] == 0
    held = g[g["ncontact"] > 0]

    def normal(row):
        a = np.array([row["x"] - fixed[0], row["y"] - fixed[1]])
        return a / np.linalg.norm(a)

    # the line of centres turns by ~ vt t_c / d during the contact; resolve the
    # impulse on its mid-contact direction (second-order in that angle)
    n_mid = normal(held.iloc[0]) + normal(held.iloc[-1])
    n_mid /= np.linalg.norm(n_mid)
    t_mid = np.array([-n_mid[1], n_mid[0]])
    J = scene.mass * (np.array([g["vx"].iloc[-1], g["vy"].iloc[-1]]) - v0)
    jn, jt = float(J @ n_mid), float(J @ t_mid)
    assert jn > 0
    return abs(jt) / jn, jt, float(g["omega"].iloc[-1]), scene


@pytest.mark.parametrize("vt_over_vn", [3.5, 10.0])
def test_grazing_impact_slips_at_mu(run_scene, vt_over_vn):
    ratio, jt, spin, scene = oblique(run_scene, vt_over_vn)
    print(f"\n[grazing vt/vn={vt_over_vn}] J_t/J_n = {ratio:.6f} (mu = 0.5)")
    assert ratio == pytest.approx(0.5, rel=1e-3)
    # the friction impulse is also what spun the grain: I d(omega) = (d/2) |J_t|
    assert abs(spin) == pytest.approx(0.5 * D * abs(jt) / scene.inertia, rel=1e-3)


@pytest.mark.parametrize("vt_over_vn", [0.1, 0.5])
def test_near_normal_impact_sticks_below_mu(run_scene, vt_over_vn):
    ratio, _, _, _ = oblique(run_scene, vt_over_vn)
    print(f"\n[near-normal vt/vn={vt_over_vn}] J_t/J_n = {ratio:.4f} (mu = 0.5)")
    assert 0.0 < ratio < 0.8 * 0.5


def sticking_pair(run_scene, dt, phase, vn=0.0866, vt=0.05):
    """Grain 0 strikes a free grain 1 at normal speed vn (along x at the touch) and
    tangential speed vt, the surfaces touching `phase` into a step; no damping, no slip
    (mu huge), no caps. Returns the contact point's tangential speed after / before."""
    gap = vn * dt * (N_FREE + phase)
    t_hit = gap / vn
    bodies = [dict(x=0.01, y=0.01 - vt * t_hit, vx=vn, vy=vt), dict(x=0.01 + D + gap, y=0.01)]
    scene = explicit_scene(bodies, **{
        "contact.eta_n": 0.0, "contact.eta_s": 0.0, "contact.mu": 1e6,
        "contact.en_max": math.inf, "contact.es_max": math.inf, "time.dt": dt,
        "time.duration": t_hit + 3e-5, "output.every": 1e-5})
    res = run_scene(scene)
    a, b = frames_of(res, 0).iloc[-1], frames_of(res, 1).iloc[-1]
    assert a["ncontact"] == 0 and b["vx"] > 0  # they met and parted
    # n = x at the touch, t = (0, 1): sliding rate (v_0 - v_1) . t + (d/2)(w_0 + w_1)
    return ((a["vy"] - b["vy"]) + 0.5 * D * (a["omega"] + b["omega"])) / vt, scene


def test_sticking_impact_starts_its_tangential_spring_without_bias(run_scene):
    for dt in (4e-7, 2e-7):
        errors = []
        for phase in (np.arange(12) + 0.5) / 12:
            ratio, scene = sticking_pair(run_scene, dt, phase)
            k2 = scene.inertia / (scene.mass * (0.5 * D) ** 2)
            exact = math.cos(math.pi * math.sqrt(scene.contact.ks / scene.contact.kn
                                                 * (1.0 + 1.0 / k2)))
            errors.append(ratio - exact)
        bias, spread = float(np.mean(errors)), float(np.mean(np.abs(errors)))
        print(f"\n[sticking pair dt={dt:g}] e_t exact {exact:.5f}; error over the contact "
              f"phases: mean {bias:+.2e}, mean |.| {spread:.2e}")
        # the error comes from where in a step the contact starts: its mean over the
        # phases is small against its size (a whole step of sliding counted at the first
        # detection gave a mean of -0.031 against 0.041 at dt = 4e-7 s)
        assert abs(bias) < 0.3 * spread
        assert spread < 0.1 * dt / 2e-7


ELASTIC = {"contact.mu": 0.0, "contact.eta_n": 0.0, "contact.eta_s": 0.0,
           "contact.en_max": math.inf, "contact.es_max": math.inf}


def _loose_grains(rng, n, width, y_lo, y_hi, speed, converge=0.0):
    pos = []
    while len(pos) < n:
        p = np.array([rng.uniform(0.0, width), rng.uniform(y_lo, y_hi)])
        if all(math.hypot(min(abs(p[0] - q[0]), width - abs(p[0] - q[0])), p[1] - q[1])
               > 1.2 * D for q in pos):
            pos.append(p)
    out = []
    for p in pos:
        v = rng.normal(0.0, speed, 2)
        v[1] -= converge * (p[1] - 0.5 * (y_lo + y_hi)) / D  # towards the mid-line
        out.append(dict(x=float(p[0]), y=float(p[1]), vx=float(v[0]), vy=float(v[1])))
    return out


def test_elastic_collisions_conserve_energy(run_scene):
    """Eight grains in a periodic box between two rows of fixed grains (bumpy walls),
    no damping, no friction, no caps: kinetic energy whenever no contact is open
    equals the initial one."""
    width, height = 10 * D, 6 * D
    walls = [dict(x=(k + 0.5) * D, y=y, fixed=True) for y in (0.0, height) for k in range(10)]
    loose = _loose_grains(np.random.default_rng(3), 8, width, 1.2 * D, height - 1.2 * D, 0.5)
    scene = explicit_scene(walls + loose, **ELASTIC, **{
        "domain.width": width, "time.dt": 2e-7, "time.duration": 0.05, "output.every": 1e-4})
    res = run_scene(scene)
    f, e = res.frames, res.energy.set_index("t")["ke"]
    open_contacts = f.groupby("t")["ncontact"].sum()
    ke = e[open_contacts.reindex(e.index).to_numpy() == 0]
    drift = float((ke / e.iloc[0] - 1.0).abs().max())
    touched = int(f[~f["fixed"]]["touched"].sum())
    wall_hits = int(f[f["fixed"]]["touched"].sum())
    print(f"\n[elastic box] {len(ke)} contact-free frames, {touched} grain-frames touched, "
          f"{wall_hits} wall-frames touched; max |KE/KE0 - 1| = {drift:.2e}")
    assert touched >= 20 and wall_hits >= 5, "too few collisions to test anything"
    assert drift < 1e-3


def test_elastic_cluster_conserves_momentum_and_energy(run_scene):
    """Free grains only: momentum is conserved to round-off (Newton's third law in
    the pair loop), energy to the step's accuracy."""
    width = 8 * D
    loose = _loose_grains(np.random.default_rng(7), 10, width, 0.0, 3 * D, 0.3, converge=0.3)
    scene = explicit_scene(loose, **ELASTIC, **{
        "domain.width": width, "time.dt": 2e-7, "time.duration": 0.02, "output.every": 1e-4})
    res = run_scene(scene)
    f = res.frames
    p = f.groupby("t")[["vx", "vy"]].sum() * scene.mass
    p_scale = scene.mass * np.hypot(f["vx"], f["vy"]).max()
    dp = float((p - p.iloc[0]).abs().to_numpy().max())
    e = res.energy.set_index("t")["ke"]
    free = f.groupby("t")["ncontact"].sum().reindex(e.index).to_numpy() == 0
    drift = float((e[free] / e.iloc[0] - 1.0).abs().max())
    touched = int(f["touched"].sum())
    print(f"\n[elastic cluster] {touched} grain-frames touched; max |dP| / (m v_max) = "
          f"{dp / p_scale:.2e}; max |KE/KE0 - 1| = {drift:.2e}")
    assert touched >= 10
    assert dp <= 1e-12 * p_scale
    assert drift < 1e-3
