"""Monte-Carlo turbulence against Nezu's statistics (eqs. 14-18; docs/model.md, "Fluid").

Tested through the kernel's own code path: very heavy grains (they barely move)
without gravity sit at fixed elevations in a flow with turbulence on; each frame's
drag force (fdx, fdy) is inverted for the relative velocity, and the fluctuation is
u' = u_r + u_p - U_e, v' = v_r + v_p. The grain velocity before the step is
recovered exactly from the one after it (drag is the only force).

Expected: s_u = 2.30 u* exp(-y/h), s_v = 1.27 u* exp(-y/h), -<u'v'> = u*^2 (1 - y/h)
(positive), all scaled by the exposed fraction of the frontal disk; a buried grain
feels nothing; with renewal "eddy" a draw is held for kappa y / s_u(y), y >= k_s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from support.formulas import disk_mean, log_law
from support.scenes import D, explicit_scene

U_STAR = 0.2
DEPTH = 0.2
KS = D
Z0 = KS / 30.0
R = 0.5 * D
DENSITY = 1.0e9  # kg/m3: 65 kg grains, displaced < 1e-6 m over a run
PER_ROW = 16


def flow(z):
    return log_law(z, U_STAR, KS, DEPTH)


def exposed_fraction(yc):
    """Share of the frontal disk above k_s/30, by the same quadrature as disk_mean."""
    return disk_mean(lambda z: (z > Z0).astype(float), yc, R)


def turbulent_scene(heights, dt, duration, renewal):
    bodies = [dict(x=(k + 0.5) * 2 * D, y=float(y)) for y in heights for k in range(PER_ROW)]
    return explicit_scene(
        bodies,
        **{"particles.density": DENSITY, "fluid.enabled": True, "turbulence.enabled": True,
           "turbulence.renewal_time": renewal, "fluid.depth": DEPTH, "fluid.origin": 0.0,
           "fluid.shear_velocity": U_STAR,
           "contact.kn": 1.0e3, "contact.ks": 1.0e3, "domain.width": 2 * D * PER_ROW,
           "time.dt": dt, "time.duration": duration, "output.every": dt, "run.seed": 11})


def fluctuations(res, scene, heights):
    """Per frame and grain: its row's height yk, u', v' from the drag the kernel applied.
    The grains drift by < 1e-6 m, so U_e is taken at the row's height."""
    f = res.frames
    f = f[f["t"] > 0].copy()
    area = 0.5 * scene.fluid.density * math.pi / 4.0 * D * D
    c_quad = area * scene.fluid.cd_inf
    c_lin = area * 24.0 * scene.fluid.viscosity / D
    fmag = np.hypot(f["fdx"], f["fdy"]).to_numpy()
    ur = (-c_lin + np.sqrt(c_lin**2 + 4.0 * c_quad * fmag)) / (2.0 * c_quad)  # |F| = (a|u|+b)|u|
    c = c_quad * ur + c_lin
    dt = scene.time.dt
    vx_before = f["vx"].to_numpy() - f["fdx"].to_numpy() / scene.mass * dt
    vy_before = f["vy"].to_numpy() - f["fdy"].to_numpy() / scene.mass * dt
    yk = np.asarray(heights, dtype=float)[f["id"].to_numpy() // PER_ROW]
    assert np.abs(f["y"].to_numpy() - yk).max() < 1e-6
    ue = np.array([disk_mean(flow, y, R) for y in heights])[f["id"].to_numpy() // PER_ROW]
    u = f["fdx"].to_numpy() / c + vx_before - ue
    v = f["fdy"].to_numpy() / c + vy_before
    return f.assign(yk=yk, u=u, v=v)


@pytest.fixture(scope="module")
def samples(run_scene_session):
    heights = [0.0, 0.02, 0.06, 0.12, 0.18, -1.2 * D]  # the first: partly buried disk
    dt = 1e-5
    scene = turbulent_scene(heights, dt, 1500 * dt, 0.5 * dt)  # a new draw every step
    return fluctuations(run_scene_session(scene), scene, heights), heights


def test_intensities_and_reynolds_stress(samples):
    data, heights = samples
    lines = []
    for y in heights[:-1]:
        s = data[data["yk"] == y]
        n = len(s)
        u, v = s["u"].to_numpy(), s["v"].to_numpy()
        ye = max(y, Z0)  # intensities at the centre, not below k_s/30
        phi = exposed_fraction(y)
        su = phi * 2.30 * U_STAR * math.exp(-ye / DEPTH)
        sv = phi * 1.27 * U_STAR * math.exp(-ye / DEPTH)
        gamma = 0.342 * (1.0 - ye / DEPTH) * math.exp(2.0 * ye / DEPTH)
        tau = phi**2 * U_STAR**2 * (1.0 - ye / DEPTH)  # Nezu's -<u'v'>
        uv = u * v
        stress, se_stress = -uv.mean(), uv.std() / math.sqrt(n)
        lines.append(f"y/h={y / DEPTH:.2f} phi={phi:.3f} N={n}: s_u {u.std():.4f}/{su:.4f}, "
                     f"s_v {v.std():.4f}/{sv:.4f}, -<u'v'> {stress:.3e}/{tau:.3e} "
                     f"(+-{se_stress:.1e}), corr {-np.corrcoef(u, v)[0, 1]:.3f}/{gamma:.3f}")
        assert n >= 20000
        assert abs(u.mean()) < 4.0 * su / math.sqrt(n)
        assert abs(v.mean()) < 4.0 * sv / math.sqrt(n)
        assert u.std() == pytest.approx(su, rel=4.0 / math.sqrt(2 * n))
        assert v.std() == pytest.approx(sv, rel=4.0 / math.sqrt(2 * n))
        assert abs(stress - tau) < 4.0 * se_stress
        assert stress > 4.0 * se_stress, "the Reynolds stress must come out positive"
    print("\n" + "\n".join(lines))


def test_buried_grain_feels_no_turbulence(samples):
    data, heights = samples
    buried = data[data["yk"] == heights[-1]]
    assert len(buried) > 0
    assert np.all(buried["fdx"] == 0.0) and np.all(buried["fdy"] == 0.0)


def test_eddy_renewal_holds_each_draw_for_the_eddy_lifetime(run_scene_session):
    dt = 1e-4
    heights = [0.003, 0.01, 0.03]  # the first below k_s: held for kappa k_s / s_u(k_s)
    scene = turbulent_scene(heights, dt, 0.12, "eddy")
    data = fluctuations(run_scene_session(scene), scene, heights)
    for y in heights:
        s = data[data["yk"] == y]
        ye = max(y, KS)
        hold = 0.4 * ye / (2.30 * U_STAR * math.exp(-ye / DEPTH))
        steps = []
        for _, g in s.groupby("id"):
            g = g.sort_values("t")
            change = np.abs(np.diff(g["u"].to_numpy())) + np.abs(np.diff(g["v"].to_numpy()))
            # within a hold u', v' drift by < 1e-7 m/s a step; a new draw jumps ~ s_u
            jumps = np.flatnonzero(change > 1e-5) + 1
            steps += list(np.diff(jumps))
        steps = np.array(steps)
        print(f"\n[eddy renewal y={y} m] hold {hold:.5f} s, intervals {np.unique(steps)} steps")
        assert len(steps) >= PER_ROW  # several renewals per grain
        # a draw is renewed at the first step with t >= t_draw + hold
        assert np.all(steps * dt >= hold - 1e-12) and np.all(steps * dt < hold + dt + 1e-12)
