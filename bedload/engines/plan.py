"""The numbers a scene renders to in YADE's and LIGGGHTS' inputs, derived once from the
scene (SI units): the bodies, the engine's domain, the inertia and gravity of eqs. 1-2,
the drag, the flow, the schedule and the physics blocks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..blocks import PhysicsBlocks, physics_blocks
from ..placement import initial_bodies
from ..constants import A2, NEZU_U, TURBULENT_SIGMAS
from ..flow import FlowTable
from ..scene import Scene
from ..schedule import Schedule, schedule

HEADROOM = 10.0  # d above the highest start position (plus the water depth) kept free


@dataclass
class Plan:
    """Everything both templates need, derived once from the scene (SI units)."""

    scene: Scene
    d: float
    width: float
    bodies: list  # dicts: id, x (in [0, width)), ix (periodic image), y, vx, vy, omega, fixed
    y_lo: float  # lowest and highest elevation of the engine's domain
    y_hi: float
    density: float  # sigma + C_M rho: the translational inertia of eq. 1 as a density
    g_eff: float  # gravity that, acting on that inertia, gives the submerged weight (eq. 2)
    schedule: Schedule  # the stages and the steps of the frames (bedload.schedule)
    drag_quad: float  # 1/2 rho A2 d^2 C_Dinf: the quadratic drag coefficient (eqs. 1, 4)
    drag_lin: float  # 1/2 rho A2 d^2 24 nu / d: the Stokes part (eq. 4)
    flow: FlowTable | None  # the sheared flow felt by a grain (bedload.flow)
    y_origin: float | None  # fixed flow origin of explicit scenes; None: after packing
    blocks: PhysicsBlocks  # which blocks of the templates the scene needs (bedload.blocks)


def plan(scene: Scene) -> Plan:
    b = initial_bodies(scene)
    d, width = scene.particles.diameter, scene.width
    image = np.floor_divide(b.x, width)
    bodies = [dict(id=k, x=float(b.x[k] - image[k] * width), ix=int(image[k]), y=float(b.y[k]),
                   vx=float(b.vx[k]), vy=float(b.vy[k]), omega=float(b.omega[k]),
                   fixed=bool(b.fixed[k])) for k in range(len(b))]
    sched = schedule(scene)
    on = physics_blocks(scene)
    fl = scene.fluid
    sigma = scene.particles.density
    rho = fl.density if on.fluid else 0.0
    c_m = fl.added_mass if on.added_mass else 0.0
    density = sigma + c_m * rho
    g_eff = scene.run.gravity * (sigma - rho) / density
    # the engines' domain in y: a bed keeps the water depth free above its top grain; free
    # bodies get the distance the fastest could cover, falling or carried by turbulence
    span = sched.n_total * sched.dt
    if scene.explicit:
        speed = max(abs(o["vy"]) for o in bodies) + TURBULENT_SIGMAS * NEZU_U * (
            scene.shear_velocity if on.turbulence else 0.0)
        below = above = speed * span + 0.5 * g_eff * span**2
    else:
        below, above = 0.0, fl.depth
    y_lo = float(b.y.min()) - d - below
    y_hi = float(b.y.max()) + above + HEADROOM * d
    area = 0.5 * fl.density * A2 * d * d
    return Plan(scene=scene, d=d, width=width, bodies=bodies, y_lo=y_lo, y_hi=y_hi,
                density=density, g_eff=g_eff, schedule=sched,
                drag_quad=area * fl.cd_inf, drag_lin=area * 24.0 * fl.viscosity / d,
                flow=FlowTable(scene) if on.fluid else None,
                y_origin=fl.origin if scene.explicit else None, blocks=on)
