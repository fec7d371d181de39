"""Fluid forces against analytic solutions (eqs. 1, 2, 4; docs/model.md, "Fluid").

* Settling in still water: the grain reaches the terminal speed of the drag law,
  W = 1/2 rho A2 d^2 (C_Dinf w + 24 nu / d) w, along the closed-form transient of
  m dv/dt = W - a v^2 - b v (m with added mass).
* A free grain without gravity is carried to the mean flow: with exposure "centre"
  its speed tends to the log law at its centre, with "area" to the average of the
  log law over its frontal disk, computed here by a 2-D quadrature over the disk.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from support.formulas import disk_mean, log_law
from support.results import frames_of
from support.scenes import D, G, explicit_scene, paper_scene

from bedload.closed_forms import drag_coefficients, settling_velocity, terminal_velocity
from bedload.flow import U_E, FlowTable

A2, A3 = math.pi / 4.0, math.pi / 6.0
RHO, SIGMA, CM = 1000.0, 2650.0, 0.5


@pytest.mark.parametrize("nu", [1.0e-6, 1.0e-4], ids=["water", "viscous"])
def test_settling_velocity_in_still_water(run_scene, nu):
    dt = 5e-5
    scene = explicit_scene(
        [dict(x=0.01, y=0.5)],
        **{"fluid.enabled": True, "fluid.shields": 0.0, "fluid.viscosity": nu,
           "run.gravity": G, "contact.kn": 1.0e3,  # one grain: no contact ever
           "time.dt": dt, "time.duration": 1.0, "output.every": 1e-2})
    a, b = drag_coefficients(scene)
    area = 0.5 * RHO * A2 * D * D
    assert (a, b) == pytest.approx((area * 0.4, area * 24.0 * nu / D), rel=1e-12)
    weight = (SIGMA - RHO) * A3 * D**3 * G
    mass = (SIGMA + CM * RHO) * A3 * D**3
    assert scene.mass == pytest.approx(mass, rel=1e-12)
    w_plus = terminal_velocity(a, b, weight)
    assert a * w_plus**2 + b * w_plus == pytest.approx(weight, rel=1e-12)
    f = frames_of(run_scene(scene), 0)
    v = -f["vy"].to_numpy()  # downward speed
    # a frame holds the velocity of the half step before it
    v_exact = settling_velocity(f["t"].to_numpy() - 0.5 * dt, mass, a, b, weight)
    transient = float(np.abs(v[1:] - v_exact[1:]).max() / w_plus)
    final = abs(v[-1] / w_plus - 1.0)
    print(f"\n[settling nu={nu:g}] terminal w = {w_plus:.6f} m/s, simulated {v[-1]:.6f} m/s "
          f"(rel. error {final:.1e}); max transient error {transient:.1e} w")
    assert final < 1e-6
    assert transient < 2e-3
    assert float(f["fdy"].iloc[-1]) == pytest.approx(weight, rel=1e-6)
    assert np.allclose(f["vx"], 0.0) and np.allclose(f["fdx"], 0.0)


U_STAR = 0.2  # m/s
DEPTH = 0.2
KS = D  # ks_over_d = 1
ORIGIN = 0.01  # m, fluid.origin of the explicit scene
HEIGHTS = np.array([-0.3, 0.75, 1.9, 3.2, 10.0, 45.0]) * D  # flow coordinates, > d apart


def flow(z):
    return log_law(z, U_STAR, KS, DEPTH)


@pytest.mark.parametrize("exposure", ["centre", "area"])
def test_free_grain_is_carried_to_the_mean_flow(run_scene, exposure):
    bodies = [dict(x=0.01 + 0.013 * k, y=ORIGIN + y) for k, y in enumerate(HEIGHTS)]
    scene = explicit_scene(
        bodies,
        **{"fluid.enabled": True, "fluid.exposure": exposure, "fluid.origin": ORIGIN,
           "fluid.shear_velocity": U_STAR,
           "fluid.depth": DEPTH, "fluid.viscosity": 1.0e-3,  # m / b = 4.4 ms relaxation
           "contact.kn": 1.0e3, "contact.ks": 1.0e3, "domain.width": 0.1,
           "time.dt": 1e-5, "time.duration": 0.12, "output.every": 1e-2})
    assert scene.run.gravity == 0.0
    res = run_scene(scene)
    last = res.frames[res.frames["t"] == res.frames["t"].max()].sort_values("id")
    assert np.allclose(last["y"].to_numpy(), HEIGHTS, rtol=0, atol=1e-15)  # stays put
    assert np.all(last["vy"].to_numpy() == 0.0)
    if exposure == "centre":
        expected = flow(HEIGHTS)
    else:
        expected = np.array([disk_mean(flow, y, 0.5 * D) for y in HEIGHTS])
    vx = last["vx"].to_numpy()
    err = np.abs(vx - expected)
    rows = ", ".join(f"y={y / D:+.2f}d: {v:.6f}/{e:.6f}" for y, v, e in zip(HEIGHTS, vx, expected))
    print(f"\n[{exposure}] vx / expected: {rows}; max |error| / u* = "
          f"{err.max() / U_STAR:.1e}")
    # the kernel interpolates a table of d/200 rows linearly; where only a sliver of
    # the disk is exposed (y = -0.3 d, U_e ~ h_exposed^2.5) that costs ~2e-4 relative
    assert np.all(err <= 1e-4 * np.abs(expected) + 1e-4 * U_STAR)
    if exposure == "centre":
        assert vx[0] == 0.0  # centre below k_s/30: no flow at all
    else:
        assert vx[0] > 0.0  # part of the disk is above k_s/30
        # the disk average sits below the centre value where U is concave
        assert np.all(expected[1:-1] < flow(HEIGHTS[1:-1]))
    # above the water depth the flow is that of the surface
    assert vx[-1] == pytest.approx(U_STAR / 0.4 * math.log(30.0 * DEPTH / KS), rel=1e-6)


def test_flow_table_is_the_disk_average_of_the_log_law():
    """The table's U_e rows (built with two quadratures: a fine one where the disk
    crosses the kinks of U at k_s/30 and h, a short one elsewhere) against the
    independent 2-D quadrature, at rows below, across and above both kinks."""
    scene = paper_scene(**{"fluid.shields": 1.5})
    table = FlowTable(scene)
    r, h = 0.5 * D, scene.fluid.depth
    rows = [table.z0 + f * r for f in (-0.99, -0.3, 0.0, 0.4, 1.2, 3.0)] + \
        [0.37 * h] + [h + f * r for f in (-1.5, -0.5, 0.0, 0.7)]
    for yc in rows:
        expected = disk_mean(lambda z: log_law(z, table.u_star, table.ks, h), yc, r)
        got = float(table.at(yc)[U_E])
        # the table is interpolated linearly on rows d/200 apart; the curvature of
        # U_e bounds that error by 1e-4 of the mean flow here
        assert got == pytest.approx(expected, rel=1e-4, abs=1e-6 * table.u_star), yc


def test_a_one_way_flow_down_a_slope_pulls_a_free_grain_with_its_weight_along_it():
    """fluid.drive = "slope" in a one-way flow: a free grain below the flow origin (U = 0
    there) with no drag (C_Dinf = 0, nu = 0) takes gravity along the slope, its whole
    weight sigma A3 d^3 g S, and its submerged weight times cos(theta) across; with the
    added mass in its inertia. Mutants: the shear drive (no force along the bed), the
    scene's weight untilted."""
    from bedload.constants import A3
    from bedload.native.run import NativeModel

    S, n, dt = 0.1, 2000, 1e-6
    fluid = {"fluid.enabled": True, "fluid.drive": "slope", "fluid.slope": S,
             "fluid.depth": 0.02, "fluid.origin": 0.04, "fluid.cd_inf": 0.0,
             "fluid.viscosity": 0.0, "run.gravity": G, "time.dt": dt}
    scene = explicit_scene([dict(x=0.01, y=0.02)], **fluid)
    model = NativeModel(scene)
    assert model.advance(n, 0.0, model.fluid_block(False), None)[:2] == (0, n)
    t, m_s = n * dt, scene.particles.density * A3 * D**3
    along = m_s * G * S * t / scene.mass
    across = -scene.weight * math.sqrt(1.0 - S * S) * t / scene.mass
    assert model.grains.vx[0] == pytest.approx(along, rel=1e-12)
    assert model.grains.vy[0] == pytest.approx(across, rel=1e-12)
    assert abs(scene.weight * t / scene.mass - abs(across)) > 1e3 * 1e-12 * abs(across)
    sheared = explicit_scene([dict(x=0.01, y=0.02)],
                             **{**fluid, "fluid.drive": "shear", "fluid.slope": 0.0,
                                "fluid.shear_velocity": 0.02})
    model = NativeModel(sheared)
    model.advance(n, 0.0, model.fluid_block(False), None)
    assert model.grains.vx[0] == 0.0
