"""The two-way fluid: a 1-D column of volume-averaged streamwise momentum over the bed.

The equations, their sources and the choices are in docs/coupling.md; the numbers (C1) to
(C6) below are that page's. The column is Maurin et al.'s (2015, Phys. Fluids 27:113302)
1-D momentum balance, written here in conservative finite-volume form so that what the
fluid loses over a step is, to round-off, what the grains and the wall took.

Geometry. The column spans y_b (the no-slip plane: the centre plane of the fixed row) to
y_b + n dz in n slabs ("cells") k = 0 .. n-1, cell k being [y_b + k dz, y_b + (k+1) dz].
The grid is staggered: the velocity u_k is the cell average (at the cell centre), the
shear stress and the mixing length live on the faces y_b + j dz, j = 0 .. n (face j is
the bottom of cell j). Elevations are metres in the kernel's frame, not flow coordinates.

Units. Stresses in Pa. Momentum and impulse per unit plan area of the column (the
periodic width W times the slab's thickness b, which is one grain diameter: the grains
are spheres confined between walls one diameter apart) in Pa s = N s/m^2.

Solid fraction. The fluid uses the volume fraction of the spheres in the slab of thickness
b = d, phi = (sphere volume in the cell) / (W b dz), not the 2-D area fraction of the
disks. Integrated over a grain the first is (2/3) of the second (sphere volume over disk
area times d), so a hexagonal bed's 0.907 becomes 0.605. Why: eps = 1 - phi is the
fluid's share of the slab's volume, and both the fluid's momentum and the drag a grain
takes (a sphere's, eq. 4) are volumes of that slab. The area fraction would leave a
hexagonal bed 9 % fluid where the spheres leave 40 %, and it reaches 1 on the centre line
of a row of touching disks, where eps = 0 would leave a cell with no fluid at all (the
spheres' slice never exceeds pi/4 there). `solid_fraction` gives both.

All functions are compiled (Numba, no fastmath) and take preallocated arrays where they
fill one, so that the kernel can call them between its steps without Python.
"""

from __future__ import annotations

import math

from .jit import kernel


def max_cells(r: float, dz: float) -> int:
    """The most cells a disk of radius r spans on a grid of step dz: the length that
    `chord_weights`' array needs."""
    return int(2.0 * r / dz) + 2


@kernel
def _below(s, r, spheres):
    """The part of a grain of radius r below s (measured from its centre, clamped to
    [-r, r]): the disk's area, int_-r^s 2 sqrt(r^2 - t^2) dt, or the sphere's volume,
    int_-r^s pi (r^2 - t^2) dt."""
    s = min(max(s, -r), r)
    if spheres:
        return math.pi * (r * r * s - s * s * s / 3.0 + 2.0 * r * r * r / 3.0)
    a = s / r
    return r * r * (math.asin(a) + a * math.sqrt(1.0 - a * a) + 0.5 * math.pi)


@kernel
def solid_fraction(y, r, y_b, dz, width, thickness, spheres, out):
    """The solid fraction of each cell from the grain centres y (all of radius r), into
    out (length n): with spheres, the volume of the spheres' slices in each cell over
    the cell's volume width x thickness x dz (what the fluid uses, module docstring);
    without, the disks' area in each cell over width x dz (thickness unused). The parts
    of grains outside the column are not counted."""
    n = out.shape[0]
    out[:] = 0.0
    for i in range(y.shape[0]):
        k0 = max(0, int(math.floor((y[i] - r - y_b) / dz)))
        k1 = min(n - 1, int(math.floor((y[i] + r - y_b) / dz)))
        for k in range(k0, k1 + 1):
            lo = y_b + k * dz - y[i]
            out[k] += _below(lo + dz, r, spheres) - _below(lo, r, spheres)
    cell = width * dz * (thickness if spheres else 1.0)
    for k in range(n):
        out[k] /= cell


@kernel
def chord_weights(yc, r, y_b, dz, n, w):
    """The share of a disk (centre yc, radius r) in each cell it covers, weighted by the
    chord 2 sqrt(r^2 - (y - yc)^2): the fraction of its area in the cell. Fills w[0:m]
    for cells k0 .. k0 + m - 1 and returns (k0, m). The parts of the disk below the
    column's bottom or above its top count to the end cells, so that the weights sum to
    one (to round-off: they telescope) and what a grain gives the fluid (`deposit`) is
    all it took."""
    k0 = min(n - 1, max(0, int(math.floor((yc - r - y_b) / dz))))
    k1 = min(n - 1, max(0, int(math.floor((yc + r - y_b) / dz))))
    m = k1 - k0 + 1
    if m > w.shape[0]:
        raise ValueError("chord_weights: w is shorter than max_cells(r, dz)")
    disk = math.pi * r * r
    below = 0.0
    for j in range(m):
        top = r if j == m - 1 else y_b + (k0 + j + 1) * dz - yc
        above = _below(top, r, False)
        w[j] = (above - below) / disk
        below = above
    return k0, m


@kernel
def sample(yc, r, u, y_b, dz, w):
    """The fluid velocity a grain at yc samples: the cell velocities over its disk,
    weighted by chord length (`chord_weights`; w is work space)."""
    k0, m = chord_weights(yc, r, y_b, dz, u.shape[0], w)
    total = 0.0
    for j in range(m):
        total += w[j] * u[k0 + j]
    return total


@kernel
def deposit(yc, r, p, y_b, dz, w, out):
    """Adds a grain's streamwise impulse p (what the fluid gave it over the coupling
    interval, per unit plan area) to out, spread over the cells of its disk with the
    weights it sampled the fluid with: the transpose of `sample`."""
    k0, m = chord_weights(yc, r, y_b, dz, out.shape[0], w)
    for j in range(m):
        out[k0 + j] += w[j] * p


@kernel
def mixing_length(phi, dz, kappa, phi_max, out):
    """The mixing length on the faces (out, length n + 1) after Li & Sawamoto (1995), (C4):
    l(y) = kappa int_y_b^y (phi_max - phi)/phi_max dy', with phi taken as phi_max in every
    cell below the highest one that reaches phi_max, so that the turbulence vanishes in
    the whole packed bed and not only where a slab happens to be dense (the pores between
    a hexagonal bed's rows are looser than phi_max). Over an impermeable bottom (phi = 0)
    it is Prandtl's kappa (y - y_b)."""
    n = phi.shape[0]
    top = -1
    for k in range(n):
        if phi[k] >= phi_max:
            top = k
    out[0] = 0.0
    for k in range(n):
        damping = 0.0 if k <= top else (phi_max - phi[k]) / phi_max
        out[k + 1] = out[k] + kappa * damping * dz


@kernel
def _conductances(u, eps, lm, dz, nu, g, nu_t):
    """g[j] = eps_j (nu + nu_t,j) / (distance between the velocities across face j), the
    stress (C2) over rho per velocity difference, for faces j = 0 .. n-1 (the top face's
    stress is the drive's); nu_t (C3) from u. Face 0 is the wall: u = 0 on it, half a
    cell below u_0, and l = 0 there. eps on an inner face is the mean of its cells'."""
    n = u.shape[0]
    g[0] = eps[0] * nu / (0.5 * dz)
    nu_t[0] = 0.0
    for j in range(1, n):
        nu_t[j] = lm[j] * lm[j] * abs(u[j] - u[j - 1]) / dz
        g[j] = 0.5 * (eps[j - 1] + eps[j]) * (nu + nu_t[j]) / dz


@kernel
def _tridiagonal(lower, diag, upper, rhs, x):
    """Thomas' algorithm for lower[k] x[k-1] + diag[k] x[k] + upper[k] x[k+1] = rhs[k];
    no pivoting: the column's matrix is diagonally dominant (eps dz > 0 on the
    diagonal). Overwrites upper and rhs."""
    n = diag.shape[0]
    upper[0] /= diag[0]
    rhs[0] /= diag[0]
    for k in range(1, n):
        pivot = diag[k] - lower[k] * upper[k - 1]
        upper[k] /= pivot
        rhs[k] = (rhs[k] - lower[k] * rhs[k - 1]) / pivot
    x[n - 1] = rhs[n - 1]
    for k in range(n - 2, -1, -1):
        x[k] = rhs[k] - upper[k] * x[k + 1]


@kernel
def wall_friction_factor(re):
    """Darcy's friction factor f of a smooth wall at the Reynolds number re = |u| D_h / nu
    of a slot between two walls (hydraulic diameter D_h twice their distance): the laminar
    96 / re, and above re = 1000 the larger of it and Prandtl's smooth-wall law
    1/sqrt(f) = 2 log10(re sqrt(f)) - 0.8 (solved by fixed-point iteration), so that f is
    continuous through the transition. 0 at re = 0."""
    if re <= 0.0:
        return 0.0
    laminar = 96.0 / re
    if re < 1000.0:
        return laminar
    x = 8.0  # 1 / sqrt(f)
    for _ in range(30):
        x = 2.0 * math.log10(re / x) - 0.8
    return max(laminar, 1.0 / (x * x))


@kernel
def _side_drag(u, nu, side, out):
    """The side walls' friction rate of each cell, (2 / W) (f / 8) |u| (1/s), from u as it
    is (lagged, as nu_t): the walls take rho eps rate u from a unit volume of the fluid
    (wall stress rho f u|u| / 8 on each of two walls W apart). side = 2 / W; 0: no walls."""
    for k in range(u.shape[0]):
        speed = abs(u[k])
        out[k] = 0.0 if side == 0.0 else \
            side * 0.125 * wall_friction_factor(speed * 2.0 / side * 2.0 / nu) * speed


@kernel
def step(u, eps, lm, impulse, dz, dt, nu, rho, tau_top, accel, side, iterations, g, nu_t):
    """One backward-Euler step of dt of the column (C1), u updated in place; returns the
    stress the walls take from the fluid at the new velocity (Pa): the bottom's, and the
    side walls' summed over the column (per unit plan area).

    rho eps_k dz (u_k' - u_k) / dt = tau_{k+1}' - tau_k' + rho eps_k accel dz
                                     - rho eps_k dz c_k u_k' - impulse_k / dt,
    tau_j' = rho g_j (u_j' - u_{j-1}') on the faces (C2, C3), tau_n = tau_top, c_k the side
    walls' friction rate (`_side_drag`, C7; side = 2 / channel width, 0 without walls).

    eps: the fluid fraction 1 - phi of each cell, held over the step (the grains' state
    at its start). lm: `mixing_length` on the faces. impulse: what the grains took from
    each cell over the step (per unit plan area, `deposit`), taken out explicitly so that
    it is exactly what they received. The drive: tau_top = rho u*^2 with accel = 0 (a
    stress at the top), or tau_top = 0 with accel = g S (gravity along a slope S, a free
    surface at the top). nu_t and c are lagged: the first solve takes them from u, each
    further one of `iterations` (Picard) from the last solution. g, nu_t: work arrays of
    length n (they end as the last solve's, whose fluxes the budget holds for)."""
    n = u.shape[0]
    lower, diag = u.copy(), u.copy()
    upper, rhs, new = u.copy(), u.copy(), u.copy()
    rate = u.copy()
    for _ in range(iterations):
        _conductances(new, eps, lm, dz, nu, g, nu_t)
        _side_drag(new, nu, side, rate)
        for k in range(n):
            inflow = dt * g[k]
            outflow = dt * g[k + 1] if k < n - 1 else 0.0
            lower[k] = -inflow if k > 0 else 0.0
            upper[k] = -outflow
            diag[k] = eps[k] * dz * (1.0 + dt * rate[k]) + inflow + outflow
            rhs[k] = eps[k] * dz * (u[k] + dt * accel) - impulse[k] / rho
        rhs[n - 1] += dt * tau_top / rho
        _tridiagonal(lower, diag, upper, rhs, new)
    u[:] = new
    walls = g[0] * u[0]
    for k in range(n):
        walls += eps[k] * dz * rate[k] * u[k]
    return rho * walls


@kernel
def momentum(u, eps, dz, rho):
    """The column's streamwise momentum per unit plan area, sum rho eps_k u_k dz (Pa s)."""
    total = 0.0
    for k in range(u.shape[0]):
        total += rho * eps[k] * u[k] * dz
    return total


@kernel
def reynolds_stress(u, eps, lm, dz, rho, out):
    """The turbulent shear stress R_xz = rho eps nu_t du/dy on the faces (out, length
    n + 1; zero on the wall and the top face), from u as it is."""
    n = u.shape[0]
    out[0] = 0.0
    out[n] = 0.0
    for j in range(1, n):
        dudy = (u[j] - u[j - 1]) / dz
        out[j] = rho * 0.5 * (eps[j - 1] + eps[j]) * lm[j] * lm[j] * abs(dudy) * dudy


@kernel
def friction_velocity(yc, y_b, dz, stress, rho):
    """The local sqrt(R_xz / rho) at yc from `reynolds_stress` on the faces, linearly
    interpolated (zero where R_xz <= 0): the velocity scale that replaces u* in Nezu's
    intensities s_u, s_v (eq. 17; docs/coupling.md, (C6)) in a two-way run."""
    n = stress.shape[0] - 1
    s = min(max((yc - y_b) / dz, 0.0), float(n))
    j = min(int(s), n - 1)
    f = s - j
    value = stress[j] * (1.0 - f) + stress[j + 1] * f
    return math.sqrt(value / rho) if value > 0.0 else 0.0


@kernel
def drag_centroid(y, fx):
    """Jackson's (1981) flow origin (C5): the centroid of the streamwise fluid force on
    the grains, sum y_i f_i / sum f_i, from their centres y and forces (or impulses
    accumulated over a time) fx; NaN where the fluid pushes nothing. A disk's chord-
    weighted force is symmetric about its centre, so the centres give the centroid of
    the force density exactly."""
    moment, total = 0.0, 0.0
    for i in range(y.shape[0]):
        moment += y[i] * fx[i]
        total += fx[i]
    return moment / total if total != 0.0 else math.nan
