"""The two-way fluid column (bedload.native.fluid_column; docs/coupling.md) against
closed forms and conservation laws, each check beside a mutant that it must reject.

* Laminar Couette (a stress at the top) and the gravity-driven half channel with a free
  surface (Poiseuille): the steady profiles exactly, and to second order in the cell.
* Turbulent shear flow over an impermeable wall: the mixing-length model's own closed
  form (second order in the cell), the log law with kappa = 0.4, the total stress.
* The momentum budget of a step: what the fluid loses is the drive minus the wall's
  friction minus what the grains took, to round-off.
* Li & Sawamoto's mixing length in a packed bed, the solid fraction of known
  arrangements against exact areas and volumes, the chord weights, Jackson's origin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from support.formulas import order_of

from bedload.native import fluid_column as fc

RHO, KAPPA = 1000.0, 0.4


def _column(n, height, phi=None, phi_max=0.6, kappa=KAPPA):
    """(dz, cell centres from the wall, eps, mixing length) of an n-cell column."""
    dz = height / n
    phi = np.zeros(n) if phi is None else phi
    lm = np.zeros(n + 1)
    fc.mixing_length(phi, dz, kappa, phi_max, lm)
    return dz, (np.arange(n) + 0.5) * dz, 1.0 - phi, lm


STEADY_DT, STEADY_STEPS = 0.2, 10000  # s: 2000 s, some 80 spin-up times H / (kappa u*)


def steady(n, height, nu, tau_top=0.0, accel=0.0, kappa=KAPPA, lm_shift=0.0):
    """The steady column without grains, from rest: 10000 steps of 0.2 s (nu_t lagged;
    a much longer step makes the lag oscillate about the steady state, 2 u'_m u'_(m+1)
    = const, and converge slowly). lm_shift: added to the mixing length (a mutant).
    Returns (cell centres from the wall, u)."""
    dz, y, eps, lm = _column(n, height, kappa=kappa)
    lm += lm_shift * dz
    u, g, nu_t, none = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    for _ in range(STEADY_STEPS):
        fc.step(u, eps, lm, none, dz, STEADY_DT, nu, RHO, tau_top, accel, 0.0, 1, g, nu_t)
    return y, u


def max_error(y, u, exact, scale):
    return float(np.abs(u - exact(y)).max() / scale)


# -- laminar closed forms ----------------------------------------------------------------
H, NU_LAMINAR = 0.01, 1.0e-3  # m, m2/s: a viscous column (turbulence off: kappa = 0)
U_STAR, SLOPE_ACCEL = 0.01, 1.0e-3  # m/s; g S in m/s2


def test_laminar_couette_is_exact():
    """tau = rho u*^2 at the top, no slip at the wall: u = u*^2 y / nu. The scheme is
    exact for a linear profile, so the error is round-off at every cell size."""
    for n in (10, 40, 160):
        y, u = steady(n, H, NU_LAMINAR, tau_top=RHO * U_STAR**2, kappa=0.0)
        top = U_STAR**2 * H / NU_LAMINAR
        assert max_error(y, u, lambda z: U_STAR**2 * z / NU_LAMINAR, top) < 1e-12, n


def _poiseuille(z):
    """Gravity g S along the flow, free surface at H: u = (g S / nu)(H y - y^2/2)."""
    return SLOPE_ACCEL / NU_LAMINAR * (H * z - 0.5 * z * z)


def _poiseuille_errors(shift):
    """Errors of the steady half channel at 10 .. 80 cells against the exact profile,
    sampled at the cell centres shifted by `shift` cells (0: where u_k lives)."""
    top = _poiseuille(H)
    out = []
    for n in (10, 20, 40, 80):
        y, u = steady(n, H, NU_LAMINAR, accel=SLOPE_ACCEL, kappa=0.0)
        out.append(max_error(y + shift * H / n, u, _poiseuille, top))
    return out


def test_laminar_free_surface_flow_converges_at_second_order():
    """The wall's half-cell flux is first order, which leaves a uniform offset of
    g S dz^2 / (8 nu): the profile converges at second order, 2.5e-3 of u(H) at 10
    cells. Mutant: the velocities read as if they lived on the faces (a staggering
    slip) converges at first order only."""
    errors = _poiseuille_errors(0.0)
    assert errors[0] == pytest.approx(0.0025, rel=1e-6)
    assert order_of([10, 20, 40, 80], errors) == pytest.approx(-2.0, abs=0.01)
    mutant = _poiseuille_errors(-0.5)
    assert order_of([10, 20, 40, 80], mutant) > -1.1


# -- turbulent shear flow over an impermeable wall ---------------------------------------
NU, U_TURB, H_TURB = 1.0e-6, 0.01, 0.1  # H+ = H u*/nu = 1000


def mixing_length_profile(y, kappa=KAPPA):
    """The exact steady profile of (C1)-(C3) under a constant stress rho u*^2 with
    l = kappa y: (nu + l^2 |u'|) u' = u*^2 gives u'+ = 2 / (1 + sqrt(1 + 4 kappa^2 y+^2)),
    whose integral from the wall is, with a = 2 kappa,
    u+ = (2/a^2) [(1 - sqrt(1 + a^2 y+^2)) / y+ + a asinh(a y+)]
    -> (1/kappa) (ln y+ + ln(4 kappa) - 1) far from the wall."""
    yp, a = y * U_TURB / NU, 2.0 * kappa
    return U_TURB * 2.0 / a**2 * ((1.0 - np.sqrt(1.0 + a * a * yp * yp)) / yp
                                  + a * np.arcsinh(a * yp))


CELLS_TURB = (200, 400, 800, 1600)


@pytest.fixture(scope="module")
def turbulent():
    """{n: (y, u)}: the steady turbulent columns, 200 to 1600 cells (dz+ 5 to 0.6)."""
    return {n: steady(n, H_TURB, NU, tau_top=RHO * U_TURB**2) for n in CELLS_TURB}


def test_turbulent_profile_converges_to_the_mixing_length_closed_form(turbulent):
    """Max error 0.44, 0.082, 0.012, 0.0031 u* at 200 .. 1600 cells (the viscous
    sublayer, y+ < 10, spans 2 cells at 200): second order over the last doubling.
    Mutant: the mixing length measured from half a cell below the wall, l = kappa
    (y + dz/2): an error of first order, 0.55 u* at 800 cells."""
    errors = [max_error(*turbulent[n], mixing_length_profile, U_TURB) for n in CELLS_TURB]
    assert errors[-1] < 4e-3
    assert order_of(CELLS_TURB[-2:], errors[-2:]) == pytest.approx(-2.0, abs=0.15)
    mutant = [max_error(*steady(n, H_TURB, NU, tau_top=RHO * U_TURB**2,
                                lm_shift=0.5 * KAPPA), mixing_length_profile, U_TURB)
              for n in (400, 800)]
    assert mutant[1] > 10.0 * errors[2]
    assert order_of((400, 800), mutant) > -1.2


def _fitted_kappa(y, u):
    """1 / slope of u/u* against ln y over the log layer 200 <= y+ <= 1000."""
    yp = y * U_TURB / NU
    band = yp >= 200.0
    return 1.0 / np.polyfit(np.log(yp[band]), u[band] / U_TURB, 1)[0]


def test_turbulent_profile_follows_the_log_law(turbulent):
    """Over 200 <= y+ <= 1000 (1600 cells) the slope of u/u* against ln y+ gives kappa
    = 0.4011, within 0.5 % (the model's own slope there is 1/kappa (1 - 1/(2 kappa
    y+))), and the profile lies within 1e-4 u* of (u*/kappa)(ln y+ + B) + u*/(2 kappa^2
    y+), with the mixing length's B = (ln 4 kappa - 1)/kappa = -1.32 (no van Driest
    damping: not the measured 5.5 of a smooth wall) and its first correction (0.016 u*
    at y+ = 200). Mutant: kappa = 0.41 in the mixing length gives 0.411."""
    y, u = turbulent[1600]
    assert _fitted_kappa(y, u) == pytest.approx(KAPPA, rel=0.005)
    yp = y * U_TURB / NU
    band = yp >= 200.0
    b = (math.log(4.0 * KAPPA) - 1.0) / KAPPA
    log_law = U_TURB / KAPPA * (np.log(yp[band]) + KAPPA * b)
    correction = U_TURB / (2.0 * KAPPA**2 * yp[band])
    assert np.abs(u[band] - log_law - correction).max() < 1e-4 * U_TURB
    y41, u41 = steady(1600, H_TURB, NU, tau_top=RHO * U_TURB**2, kappa=0.41)
    assert _fitted_kappa(y41, u41) != pytest.approx(KAPPA, rel=0.005)


def test_steady_total_stress_is_the_imposed_one_and_sets_the_local_friction_velocity(
        turbulent):
    """At steady state the viscous plus turbulent stress on every face is rho u*^2 (to
    1e-9), and friction_velocity, sqrt(R_xz/rho) interpolated between the faces, is the
    closed form's u* sqrt(1 - u'+) (0.988 u* at y+ = 100, 0.9986 u* at 900) to 1e-4:
    far from the wall Nezu's intensities keep their one-way scale. Mutant: the Reynolds
    stress alone, read as the total, misses the wall's stress."""
    n = 1600
    y, u = turbulent[n]
    dz, _, eps, lm = _column(n, H_TURB)
    stress = np.zeros(n + 1)
    fc.reynolds_stress(u, eps, lm, dz, RHO, stress)
    viscous = RHO * NU * np.diff(np.concatenate([[0.0], u])) / np.concatenate(
        [[0.5 * dz], np.full(n - 1, dz)])
    total = stress[:n] + viscous
    assert np.abs(total / (RHO * U_TURB**2) - 1.0).max() < 1e-9
    assert np.abs(stress[:n] / (RHO * U_TURB**2) - 1.0).max() > 0.9  # mutant: R alone
    faces = np.arange(n + 1) * dz
    for yp in (100.0, 300.0, 900.0):
        yc = yp * NU / U_TURB
        u_loc = fc.friction_velocity(yc, 0.0, dz, stress, RHO)
        assert u_loc == pytest.approx(math.sqrt(np.interp(yc, faces, stress) / RHO),
                                      rel=1e-12)
        gradient = 2.0 / (1.0 + math.sqrt(1.0 + 4.0 * KAPPA**2 * yp**2))  # u'+
        assert u_loc == pytest.approx(U_TURB * math.sqrt(1.0 - gradient), rel=1e-4), yp


# -- momentum budget ---------------------------------------------------------------------
def budget_residual(before, after, eps, dz, dt, tau_top, accel, wall, impulse):
    """(fluid's momentum change) - (drive - wall friction - impulse to the grains) over
    one step, relative to the column's momentum (whose round-off bounds it)."""
    change = fc.momentum(after, eps, dz, RHO) - fc.momentum(before, eps, dz, RHO)
    drive = dt * (tau_top + RHO * accel * float(np.sum(eps)) * dz)
    budget = drive - dt * wall - float(np.sum(impulse))
    return abs(change - budget) / fc.momentum(np.abs(before), eps, dz, RHO)


CHANNEL = 0.0065  # m: Frey's flume, side walls 6.5 mm apart


@pytest.mark.parametrize("tau_top, accel", [(RHO * 0.03**2, 0.0), (0.0, 9.81 * 2e-3)],
                         ids=["shear", "slope"])
@pytest.mark.parametrize("iterations", [1, 3])
@pytest.mark.parametrize("side", [0.0, 2.0 / CHANNEL], ids=["no-walls", "side-walls"])
def test_a_step_conserves_momentum_to_round_off(tau_top, accel, iterations, side):
    """A random bed (solid fraction up to 0.6), random velocities and grain impulses, one
    step of 1e-4 s, with and without side walls: the budget closes to 1e-14 of the
    column's momentum (the change is some 3e-5 of it). Mutants: the grains' impulse given
    to the fluid instead of taken from it (the wrong sign) leaves twice the impulse
    unbalanced; with side walls, a wall stress of the bottom alone leaves theirs."""
    rng = np.random.default_rng(7)
    n, d = 400, 0.005
    phi = np.clip(0.6 * (1.0 - np.linspace(0.0, 2.5, n)), 0.0, None) * rng.uniform(0.8, 1.0, n)
    dz, _, eps, lm = _column(n, 20.0 * d, phi=phi)
    u = np.cumsum(rng.uniform(0.0, 2e-3, n))
    impulse = rng.uniform(0.0, 1e-5, n) * (phi > 0)
    g, nu_t = np.zeros(n), np.zeros(n)
    for sign in (1.0, -1.0):
        after = u.copy()
        wall = fc.step(after, eps, lm, sign * impulse, dz, 1e-4, 1e-6, RHO, tau_top, accel,
                       side, iterations, g, nu_t)
        residual = budget_residual(u, after, eps, dz, 1e-4, tau_top, accel, wall, impulse)
        if sign > 0:
            assert residual < 1e-14
            bottom = RHO * g[0] * after[0]
            if side:
                assert budget_residual(u, after, eps, dz, 1e-4, tau_top, accel, bottom,
                                       impulse) > 1e-6
        else:
            assert residual > 1e-6


# -- the side walls of a one-grain-wide flume (C7) ----------------------------------------
def prandtl_residual(re, f):
    return 1.0 / math.sqrt(f) - (2.0 * math.log10(re * math.sqrt(f)) - 0.8)


def test_wall_friction_factor_is_laminar_then_prandtls_smooth_wall_law():
    """96 / Re in the laminar range; Prandtl's smooth-wall law in the turbulent one (Re =
    1e5: f = 0.0180, the Moody chart's smooth curve); continuous where they cross."""
    assert fc.wall_friction_factor(500.0) == pytest.approx(96.0 / 500.0, rel=1e-15)
    assert fc.wall_friction_factor(0.0) == 0.0
    f = fc.wall_friction_factor(1e5)
    assert abs(prandtl_residual(1e5, f)) < 1e-9
    assert f == pytest.approx(0.0180, abs=1e-4)
    res = np.linspace(900.0, 5000.0, 41001)
    fs = np.array([fc.wall_friction_factor(r) for r in res])
    assert np.abs(np.diff(fs)).max() < 5e-5  # no jump at the transition (slope: 1.2e-5)


def test_side_walls_hold_a_uniform_flow_down_a_slope():
    """A deep free-surface column down a slope S = 0.01 between walls 6.5 mm apart, the
    turbulence off: above the bottom's boundary layer the walls alone balance gravity,
    g S = (2 / W) (f / 8) u^2, so the top cell's speed is that closed form's (solved here
    by bisection on the same friction law) to 1e-6. Mutant: one wall (side = 1 / W) gives
    a flow sqrt(2) times faster."""
    accel, n, height, nu = 9.81 * 0.01, 200, 0.1, 1.0e-6
    dz, _, eps, lm = _column(n, height, kappa=0.0)

    def top_speed(side):
        u, g, nu_t, none = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        for _ in range(STEADY_STEPS):
            fc.step(u, eps, lm, none, dz, STEADY_DT, nu, RHO, 0.0, accel, side, 1, g, nu_t)
        return u[-1]

    def uniform(side):
        lo, hi = 1e-6, 10.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            re = mid * 4.0 / side / nu
            if side * 0.125 * fc.wall_friction_factor(re) * mid * mid > accel:
                hi = mid
            else:
                lo = mid
        return 0.5 * (lo + hi)

    exact = uniform(2.0 / CHANNEL)
    assert 4.0 * exact / (2.0 / CHANNEL) / nu > 2000  # a turbulent wall flow
    assert top_speed(2.0 / CHANNEL) == pytest.approx(exact, rel=1e-6)
    assert top_speed(1.0 / CHANNEL) > 1.3 * exact


# -- the mixing length in a packed bed ---------------------------------------------------
def test_mixing_length_vanishes_in_the_packed_bed():
    """A bed at phi_max up to y_s (with looser pores between its rows), a transition
    that halves the damping over 1 d, clear fluid above: l = 0 through the bed,
    kappa (phi_max - phi)/phi_max integrated over the transition, then kappa per unit
    height. Mutants: no damping (Prandtl's kappa y) and the damping without the bed
    rule (the pores' l > 0) both fail."""
    d, n, phi_max = 0.005, 200, 0.6
    dz = 20.0 * d / n
    y = (np.arange(n) + 0.5) * dz
    bed = y < 5.0 * d
    phi = np.where(bed, phi_max * (1.0 - 0.1 * (np.sin(y / d * 7.0) > 0)), 0.0)
    phi[bed & (y > 4.95 * d)] = phi_max
    transition = (y > 5.0 * d) & (y < 6.0 * d)
    phi[transition] = 0.5 * phi_max
    lm = np.zeros(n + 1)
    fc.mixing_length(phi, dz, KAPPA, phi_max, lm)
    faces = np.arange(n + 1) * dz

    def check(l):
        inside = faces <= 5.0 * d + 1e-12
        at_top = np.interp(6.0 * d, faces, l)
        return (np.abs(l[inside]).max() < 1e-15
                and at_top == pytest.approx(0.5 * KAPPA * d, rel=1e-9)
                and np.allclose(np.diff(l[faces >= 6.0 * d - 1e-12]), KAPPA * dz, rtol=1e-9))
    assert check(lm)
    assert not check(KAPPA * faces)  # mutant: no damping
    local = np.concatenate([[0.0], np.cumsum(KAPPA * dz * (phi_max - phi) / phi_max)])
    assert not check(local)  # mutant: no bed rule


def test_mixing_length_over_an_impermeable_bottom_is_prandtls():
    lm = np.zeros(51)
    fc.mixing_length(np.zeros(50), 0.1, KAPPA, 0.6, lm)
    assert np.allclose(lm, KAPPA * 0.1 * np.arange(51), rtol=1e-14, atol=0.0)


# -- solid fraction and chord weights -----------------------------------------------------
D = 0.005
R = 0.5 * D


def _segment_area(h):
    """Area of a disk of radius R beyond a line h from its centre (0 <= h <= R)."""
    return R * R * math.acos(h / R) - h * math.sqrt(R * R - h * h)


def _cap_volume(h):
    """Volume of a sphere of radius R beyond a plane h from its centre: pi c^2 (3R - c)/3."""
    c = R - h
    return math.pi * c * c * (3.0 * R - c) / 3.0


def _fractions(y, dz, n, spheres, width=5 * D, y_b=0.0):
    out = np.zeros(n)
    fc.solid_fraction(np.asarray(y, dtype=float), R, y_b, dz, width, D, spheres, out)
    return out


def _point_average(y, dz, n, spheres, width=5 * D, y_b=0.0):
    """Mutant: each grain counted whole in the cell of its centre (HydroForceEngine's
    point-particle average)."""
    out = np.zeros(n)
    for yc in y:
        out[int((yc - y_b) // dz)] += (math.pi * D**3 / 6.0 if spheres else math.pi * R * R)
    return out / (width * dz * (D if spheres else 1.0))


@pytest.mark.parametrize("fractions", [_fractions, _point_average], ids=["code", "mutant"])
def test_solid_fraction_of_a_grain_cut_by_a_face(fractions):
    """A grain 0.3 R below a face: the cell above holds the disk's segment, and the
    sphere's cap, beyond 0.3 R (exact formulas), the cell below the rest."""
    dz, width = 2.0 * D, 5 * D
    yc = dz - 0.3 * R
    area = fractions([yc], dz, 2, False) * width * dz
    volume = fractions([yc], dz, 2, True) * width * D * dz
    ok = (area[1] == pytest.approx(_segment_area(0.3 * R), rel=1e-12)
          and area[0] == pytest.approx(math.pi * R * R - _segment_area(0.3 * R), rel=1e-12)
          and volume[1] == pytest.approx(_cap_volume(0.3 * R), rel=1e-12)
          and volume[0] == pytest.approx(math.pi * D**3 / 6.0 - _cap_volume(0.3 * R),
                                         rel=1e-12))
    assert ok == (fractions is _fractions)


def test_hexagonal_bed_area_and_volume_fractions():
    """Rows of 5 grains in a 5 d period, sqrt(3)/2 d apart: over whole periods inside
    the bed the disks' area fraction is pi / (2 sqrt 3) = 0.9069 and the spheres' volume
    fraction in the slab one grain thick pi / (3 sqrt 3) = 0.6046, its (2/3); over the
    column the volume is the grains' to round-off. A row of touching disks fills its
    centre line (area fraction 1), the spheres' slices pi/4 of it."""
    spacing = math.sqrt(3.0) / 2.0 * D
    rows = 12
    y = np.repeat(D + spacing * np.arange(rows), 5)
    per_row_cells = 40
    dz = spacing / per_row_cells
    n = int(round((D + spacing * rows + D) / dz))
    area, volume = _fractions(y, dz, n, False), _fractions(y, dz, n, True)
    start = int(round((D + 3 * spacing) / dz))
    window = slice(start, start + 6 * per_row_cells)
    assert area[window].mean() == pytest.approx(math.pi / (2.0 * math.sqrt(3.0)), rel=1e-12)
    assert volume[window].mean() == pytest.approx(math.pi / (3.0 * math.sqrt(3.0)), rel=1e-12)
    assert volume.sum() * dz * 5 * D * D == pytest.approx(y.size * math.pi * D**3 / 6.0,
                                                          rel=1e-12)
    line = _fractions(np.full(5, 0.5 * dz + D), dz, int(2 * D / dz) + 1, False)
    thin = _fractions(np.full(5, 0.5 * dz + D), dz, int(2 * D / dz) + 1, True)
    row = int(D / dz)
    assert line[row] == pytest.approx(1.0, abs=1e-3)
    assert thin[row] == pytest.approx(math.pi / 4.0, abs=1e-3)


def test_chord_weights_sum_to_one_and_sample_a_linear_profile():
    """Weights of random disks on grids d/10 and d/20, across the column's ends too, sum
    to one; for u = a y the chord-weighted sample is a y_c up to the cell's second moment
    (within a dz^2 / d). Mutant: the chord at the cell's centre times dz (the
    midpoint rule) does not sum to one."""
    rng = np.random.default_rng(3)
    for dz in (D / 10.0, D / 20.0):
        n = int(round(10 * D / dz))
        w = np.zeros(fc.max_cells(R, dz))
        u = (np.arange(n) + 0.5) * dz * 7.0
        for yc in rng.uniform(-R, 10 * D + R, 200):
            k0, m = fc.chord_weights(yc, R, 0.0, dz, n, w)
            assert abs(w[:m].sum() - 1.0) < 1e-13
            if R <= yc <= 10 * D - R:
                assert fc.sample(yc, R, u, 0.0, dz, w) == pytest.approx(7.0 * yc,
                                                                         abs=7.0 * dz * dz / D)
                centres = (k0 + np.arange(m) + 0.5) * dz
                chord = 2.0 * np.sqrt(np.clip(R * R - (centres - yc) ** 2, 0.0, None))
                assert abs((chord * dz).sum() / (math.pi * R * R) - 1.0) > 1e-6  # mutant


def test_deposit_hands_the_fluid_all_the_grains_took():
    """The grains' impulses spread with their weights add up to their sum exactly."""
    rng = np.random.default_rng(5)
    dz, n = D / 20.0, 200
    w, out = np.zeros(fc.max_cells(R, dz)), np.zeros(n)
    y, p = rng.uniform(0.0, n * dz, 69), rng.normal(size=69)
    for yc, pi in zip(y, p):
        fc.deposit(yc, R, pi, 0.0, dz, w, out)
    assert out.sum() == pytest.approx(p.sum(), rel=1e-13, abs=1e-13)


def test_drag_centroid():
    """Jackson's origin of forces 1, 3 on grains at 0.01, 0.02 m: 0.0175 m; none: NaN."""
    assert fc.drag_centroid(np.array([0.01, 0.02]), np.array([1.0, 3.0])) == \
        pytest.approx(0.0175, rel=1e-15)
    assert math.isnan(fc.drag_centroid(np.array([0.01]), np.array([0.0])))
