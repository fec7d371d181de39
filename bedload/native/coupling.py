"""Two-way coupling in the native model: the fluid column (fluid_column.py) and the
grains, exchanging momentum once every coupling interval (docs/coupling.md, "The kernel
wiring").

The kernel (kernel.py) takes the column's side as one argument, `column`, a
structures.Column, or None for a one-way scene (Numba prunes it: a one-way run compiles
none of this). Over an interval of `steps` kernel steps:

1. `begin` (here): from the grains' positions at its start, the solid fraction of each
   cell and the mixing length; each loose grain's fluid velocity `sample`d from the
   column (it replaces the log-law table's U_e in the drag) and the Nezu scale
   `friction_velocity` / u* at its centre (it multiplies the table's s_u, s_v); the
   grains' impulse and velocity at the start kept.
2. the kernel runs the interval's steps, adding each loose grain's streamwise drag times
   dt to Column.impulse.
3. `end` (here): each grain's streamwise impulse from the fluid is its drag impulse plus
   that of the added mass, -C_M rho V (v_end - v_start) (the added mass is in the
   grain's inertia, eq. 1: the fluid's share of its acceleration), deposited over the
   cells with the weights the grain sampled with (`deposit`, the transpose of
   `sample`), per unit plan area (W d); then one implicit `step` of the column with it.
   The budget of the interval (the drive's impulse, the wall's, the grains', the
   column's momentum before and after) and Jackson's centroid sums are accumulated.

Everything per grain is compiled (these functions), so that an interval costs the
kernel's steps plus one pass over the grains and one tridiagonal solve.
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import A3
from .fluid_column import (deposit, friction_velocity, max_cells, mixing_length,
                           momentum, reynolds_stress, sample, solid_fraction, step)
from .jit import kernel

KAPPA_COLUMN = 0.4  # the mixing length's kappa (C4), as fluid_column's tests take it
# the budget's entries (Pa s, per unit plan area of the column), accumulated over a run
# the drive's impulse, the wall's friction, the impulse the grains took, the change of
# the column's momentum: change = drive - wall - grains to round-off
BUDGET = ("drive", "wall", "grains", "change")
DRIVE, WALL, GRAINS, CHANGE = range(len(BUDGET))


@kernel
def begin(y, invm, vx, r, y_b, dz, width, thickness, u_star, phi_max, u, phi, eps, lm,
          stress, rho, ue, scale, impulse, v_start, y_start, w):
    """The start of an interval (module docstring, 1): phi, eps, lm of the column from the
    grains' centres y; each loose grain's fluid velocity ue and Nezu scale; impulse
    cleared; vx and y kept."""
    solid_fraction(y, r, y_b, dz, width, thickness, True, phi)
    for k in range(phi.shape[0]):
        eps[k] = 1.0 - phi[k]
    mixing_length(phi, dz, KAPPA_COLUMN, phi_max, lm)
    reynolds_stress(u, eps, lm, dz, rho, stress)
    for i in range(y.shape[0]):
        impulse[i] = 0.0
        v_start[i] = vx[i]
        y_start[i] = y[i]
        if invm[i] == 0.0:
            ue[i] = 0.0
            scale[i] = 0.0
            continue
        ue[i] = sample(y[i], r, u, y_b, dz, w)
        scale[i] = friction_velocity(y[i], y_b, dz, stress, rho) / u_star if u_star > 0.0 \
            else 0.0


@kernel
def end(invm, vx, r, y_b, dz, area, added, u, eps, lm, rho, dt, nu, tau_top, accel, side,
        impulse, v_start, y_start, cells, g, nu_t, w, budget, centroid):
    """The end of an interval (module docstring, 3): the grains' impulse deposited, one
    implicit step of dt; the budget and Jackson's sums (centroid: sum y f, sum f of the
    drag impulses) accumulated. `area`: the column's plan area W d; `added`: C_M rho V."""
    cells[:] = 0.0
    total = 0.0
    for i in range(vx.shape[0]):
        if invm[i] == 0.0:
            continue
        p = impulse[i] - added * (vx[i] - v_start[i])
        deposit(y_start[i], r, p / area, y_b, dz, w, cells)
        total += p / area
        centroid[0] += y_start[i] * impulse[i]
        centroid[1] += impulse[i]
    before = momentum(u, eps, dz, rho)
    column = 0.0
    for k in range(eps.shape[0]):
        column += eps[k] * dz
    wall = step(u, eps, lm, cells, dz, dt, nu, rho, tau_top, accel, side, 1, g, nu_t)
    after = momentum(u, eps, dz, rho)
    budget[DRIVE] += dt * (tau_top + rho * accel * column)
    budget[WALL] += dt * wall
    budget[GRAINS] += total
    budget[CHANGE] += after - before
    return after - before - dt * (tau_top + rho * accel * column) + dt * wall + total


def initial_profile(y_cells, y_origin, u_star, ks):
    """The column's velocity at the start of the sheared run: the one-way log law
    (u*/kappa) ln(30 (y - y_origin) / k_s) at the cell centres, zero below k_s/30 above
    the origin, so that the column starts near its steady state (its spin-up, about
    H / (kappa u*), is then only the bed's adjustment)."""
    from ..flow import log_law
    return np.ascontiguousarray(log_law(y_cells - y_origin, u_star, ks), dtype=float)


def packed_phi_max(phi, y_b, dz, y_top):
    """phi_max of the mixing length (C4), measured on the packed bed: the mean solid
    fraction of the cells from y_b to y_top (the packed surface less a diameter, below
    which the bed is packed); pi / (3 sqrt 3), the hexagonal bed's, where that is less
    than ten cells."""
    hexagonal = math.pi / (3.0 * math.sqrt(3.0))
    k = int((y_top - y_b) / dz)
    if k < 10:
        return hexagonal
    return float(np.mean(phi[:k]))


def floor(y, fixed) -> float:
    """The column's floor, its no-slip plane: the mean centre of the fixed grains (the
    floor y = 0 without any)."""
    return float(np.mean(y[fixed])) if fixed.any() else 0.0


def flow_depth(scene, y, fixed, y_origin) -> float:
    """The flow's depth above the origin of a column whose fluid.depth is measured from
    its floor (fluid.depth_from = "bottom"); SceneError where the free surface would lie
    at or below the packed bed's origin."""
    from ..errors import SceneError
    y_floor = floor(y, fixed)
    depth = y_floor + scene.fluid.depth - y_origin
    if depth <= 0.0:
        d = scene.particles.diameter
        raise SceneError(f"scene key 'fluid.depth': {scene.fluid.depth:g} m above the "
                         f"bottom puts the free surface {-depth / d:.3g} d below the packed "
                         f"bed's surface ({(y_origin - y_floor) / d:.3g} d above the "
                         "bottom): give a deeper flow or a thinner bed")
    return depth


def slab_thickness(scene) -> float:
    """The thickness b of the slab the column's solid fraction is taken over: the flume's
    channel width where the scene gives one, else one diameter (docs/coupling.md)."""
    return scene.fluid.channel_width or scene.particles.diameter


__all__ = ["BUDGET", "begin", "end", "flow_depth", "floor", "initial_profile",
           "packed_phi_max", "slab_thickness"]


class TwoWay:
    """The column of one run and its coupling to a NativeModel's grains (module
    docstring). Built at the start of the sheared stage, once the flow origin is known:
    the column spans the fixed row's centre plane y_b (the floor, y = 0, without a fixed
    grain) to fluid.depth above the flow origin."""

    def __init__(self, scene, grains, fixed, y_origin):
        from .structures import Column
        fl, d = scene.fluid, scene.particles.diameter
        self.scene = scene
        self.r = 0.5 * d
        self.dz = fl.cell_size * d
        self.y_b = floor(grains.y, fixed)
        top = y_origin + fl.depth
        self.n_cells = max(2, int(round((top - self.y_b) / self.dz)))
        self.width, self.thickness = scene.width, slab_thickness(scene)
        self.area = scene.width * self.thickness
        # the side walls' friction per unit volume over rho u|u| f/8: 2 / channel width
        self.side = 2.0 / fl.channel_width if fl.channel_width > 0 else 0.0
        self.rho, self.nu = fl.density, fl.viscosity
        self.u_star = scene.shear_velocity
        self.steps = max(1, int(round(fl.coupling_interval / scene.time.dt)))
        self.dt = self.steps * scene.time.dt  # the interval, a whole number of steps
        self.tau_top = 0.0 if fl.drive == "slope" else self.rho * self.u_star**2
        self.accel = scene.run.gravity * (fl.slope if fl.drive == "slope" else 0.0)
        # the added mass C_M rho A3 d^3 (eq. 1): in the grain's inertia (Scene.mass)
        self.added = fl.added_mass * fl.density * A3 * d**3
        n = grains.x.size
        self.u = initial_profile(self.y_b + (np.arange(self.n_cells) + 0.5) * self.dz,
                                 y_origin, self.u_star, fl.ks_over_d * d)
        self.phi = np.zeros(self.n_cells)
        self.eps = np.ones(self.n_cells)
        self.lm = np.zeros(self.n_cells + 1)
        self.stress = np.zeros(self.n_cells + 1)
        self.cells = np.zeros(self.n_cells)
        self.g = np.zeros(self.n_cells)
        self.nu_t = np.zeros(self.n_cells)
        self.w = np.zeros(max_cells(self.r, self.dz))
        self.v_start = np.zeros(n)
        self.y_start = np.zeros(n)
        self.budget = np.zeros(len(BUDGET))
        self.centroid = np.zeros(2)
        self.residual = 0.0  # the largest |budget residual| of an interval (Pa s)
        self.momentum_scale = 0.0  # the largest column momentum seen (Pa s)
        self.into = 0  # steps done in the current interval
        self.block = Column(ue=np.zeros(n), scale=np.zeros(n), impulse=np.zeros(n))
        # phi_max from the packed bed as it is now (the start of the sheared run)
        solid_fraction(grains.y, self.r, self.y_b, self.dz, self.width, self.thickness, True,
                       self.phi)
        self.phi_max = packed_phi_max(self.phi, self.y_b, self.dz, y_origin - d)

    def begin(self, grains):
        c = self.block
        begin(grains.y, grains.inv_mass, grains.vx, self.r, self.y_b, self.dz, self.width,
              self.thickness, self.u_star, self.phi_max, self.u, self.phi, self.eps, self.lm,
              self.stress, self.rho, c.ue, c.scale, c.impulse, self.v_start, self.y_start,
              self.w)

    def end(self, grains):
        residual = end(grains.inv_mass, grains.vx, self.r, self.y_b, self.dz, self.area,
                       self.added, self.u, self.eps, self.lm, self.rho, self.dt, self.nu,
                       self.tau_top, self.accel, self.side, self.block.impulse, self.v_start,
                       self.y_start, self.cells, self.g, self.nu_t, self.w, self.budget,
                       self.centroid)
        self.residual = max(self.residual, abs(residual))
        self.momentum_scale = max(self.momentum_scale,
                                  abs(momentum(self.u, self.eps, self.dz, self.rho)))

    def advance(self, model, n_steps, t0, fluid, turb):
        """n_steps of the model, the column stepped at the end of every interval:
        (status, done, culprit, value) as NativeModel.advance."""
        done = 0
        dt = self.scene.time.dt
        while done < n_steps:
            if self.into == 0:
                self.begin(model.grains)
            ran_for = min(self.steps - self.into, n_steps - done)
            status, ran, culprit, value = model.advance(ran_for, t0 + done * dt, fluid, turb,
                                                        self.block)
            done += ran
            self.into += ran
            if status != 0:
                return status, done, culprit, value
            if self.into == self.steps:
                self.end(model.grains)
                self.into = 0
        return 0, done, -1, 0.0

    # -- what a run records ---------------------------------------------------------
    def record(self) -> dict:
        """meta.json's "two_way": the grid, phi_max, the profile now, Jackson's origin and
        the momentum budget of the run (Pa s per unit plan area)."""
        b = dict(zip(BUDGET, (float(v) for v in self.budget)))
        b["residual"] = b["change"] - (b["drive"] - b["wall"] - b["grains"])
        b["largest_interval_residual"] = self.residual
        b["momentum_scale"] = self.momentum_scale
        stress = np.zeros(self.n_cells + 1)
        reynolds_stress(self.u, self.eps, self.lm, self.dz, self.rho, stress)
        y0 = self.centroid[0] / self.centroid[1] if self.centroid[1] != 0 else None
        return dict(y_b=self.y_b, cell_size=self.dz, n_cells=self.n_cells,
                    interval_s=self.dt, interval_steps=self.steps, phi_max=self.phi_max,
                    drag_centroid_origin=y0, budget=b,
                    profile=dict(y=(self.y_b + (np.arange(self.n_cells) + 0.5)
                                    * self.dz).tolist(), u=self.u.tolist(),
                                 phi=self.phi.tolist(), reynolds_stress_faces=stress.tolist()))

    def state(self) -> dict:
        return dict(column_u=self.u, column_budget=self.budget, column_centroid=self.centroid,
                    column_into=np.int64(self.into), column_v_start=self.v_start,
                    column_y_start=self.y_start, column_impulse=self.block.impulse,
                    column_ue=self.block.ue, column_scale=self.block.scale,
                    column_phi=self.phi, column_eps=self.eps, column_lm=self.lm,
                    column_residual=np.float64(self.residual),
                    column_phi_max=np.float64(self.phi_max),
                    column_momentum_scale=np.float64(self.momentum_scale))

    def restore(self, saved: dict):
        for name, a in (("u", self.u), ("budget", self.budget), ("centroid", self.centroid),
                        ("v_start", self.v_start), ("y_start", self.y_start),
                        ("impulse", self.block.impulse), ("ue", self.block.ue),
                        ("scale", self.block.scale), ("phi", self.phi), ("eps", self.eps),
                        ("lm", self.lm)):
            a[:] = saved.pop(f"column_{name}")
        self.into = int(saved.pop("column_into"))
        self.residual = float(saved.pop("column_residual"))
        self.phi_max = float(saved.pop("column_phi_max"))
        self.momentum_scale = float(saved.pop("column_momentum_scale"))

