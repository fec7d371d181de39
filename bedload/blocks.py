"""A scene's physics blocks: the parts of the model a scene switches on.

One function of the scene that every code reads: the native model passes a block it
leaves out as None, so that Numba compiles a kernel without it (one specialisation per
combination: `kernel`); the engines' templates render only the blocks it holds; and
`bedload warmup` names the kernels it compiles by them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .scene import Scene
from .schedule import Stage, schedule

# the blocks the native kernel takes as None where a scene leaves them out
KERNEL = ("friction", "cap_n", "cap_s", "gravity", "fluid", "turbulence", "collisions",
          "two_way")


@dataclass(frozen=True)
class PhysicsBlocks:
    friction: bool  # the tangential spring, dashpot and Coulomb slip (eqs. 9-13): mu > 0
    cap_n: bool  # the cap of the normal spring e_n: contact.en_max finite
    cap_s: bool  # the cap of the tangential spring e_s: es_max finite, with friction
    gravity: bool  # the submerged weight (eq. 2): run.gravity > 0
    fluid: bool  # drag (eqs. 1, 4) and buoyancy (eq. 2)
    added_mass: bool  # C_M rho in the inertia of eq. 1 (with the fluid)
    turbulence: bool  # the fluctuations (eqs. 14-18), in the sheared run only
    fixed: bool  # a grain that never moves (the bed's fixed row)
    packing: bool  # a packing stage with steps (bedload.schedule)
    origin: bool  # the flow origin is found on the packed bed (a bed in a fluid)
    collisions: bool  # the impacts each grain begins are counted (output.collisions)
    contacts: bool  # the contacts are saved at every frame (output.contacts)
    # the fluid column of two-way coupling (fluid.coupling; bedload.native.coupling), in
    # the sheared run only: the packing settles in still water, one-way
    two_way: bool = False

    @property
    def caps(self) -> bool:
        """Either cap: where the kernel counts the cap tally."""
        return self.cap_n or self.cap_s

    def at(self, stage: Stage) -> "PhysicsBlocks":
        """The blocks of one stage: the packing settles in still water, no turbulence."""
        return replace(self, turbulence=False, two_way=False) if stage.still else self

    def kernel(self) -> tuple[str, ...]:
        """The blocks of KERNEL these hold: what one kernel specialisation is compiled
        with."""
        return tuple(name for name in KERNEL if getattr(self, name))


def physics_blocks(scene: Scene) -> PhysicsBlocks:
    fixed = any(b.fixed for b in scene.body) if scene.explicit else scene.bed.fixed_row
    return PhysicsBlocks(
        friction=scene.friction_on, cap_n=scene.cap_n is not None,
        cap_s=scene.friction_on and scene.cap_s is not None, gravity=scene.run.gravity > 0,
        fluid=scene.fluid_on, added_mass=scene.fluid_on, turbulence=scene.turbulence_on,
        fixed=fixed, packing=schedule(scene).n_pack > 0,
        origin=scene.fluid_on and not scene.explicit, collisions=scene.output.collisions,
        contacts=scene.output.contacts,
        two_way=scene.fluid_on and scene.fluid.coupling == "two-way")


def kernels(scene: Scene) -> list[tuple[str, ...]]:
    """The kernel specialisations a run of `scene` compiles, one per stage, in order."""
    b = physics_blocks(scene)
    return list(dict.fromkeys(b.at(s).kernel() for s in schedule(scene).stages))
