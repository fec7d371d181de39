"""Whose setup the suites build their scenes from: the paper's (each suite's scenes as
docs/crosscheck.md describes them, after Table 1) or a user's scene (`bedload crosscheck
--scene FILE`, the Context's `base`).

Every suite derives its scenes from the base with `Scene.replace` and the helpers here,
so that the paper's setup is one base among others: `base` None is the paper's, and each
helper then gives back exactly the scene the suite has always run. What a suite keeps of
its own (durations, the sizes of its beds, the impacts' speeds, the map's fractions of
the critical step) it keeps for any scene; what the paper's numbers fix there (a time
step, a grain's size, kn) follows the scene.
"""

from __future__ import annotations

from pathlib import Path

from ..data import resolve_scene
from ..scene import Scene, load_scene
from ..stability import verdict
from .variants import VARIANTS, variant

TABLE1 = Scene()  # the paper's grain, contact and fluid constants (Table 1)
# where a scene's own dt is past the check's limit under a law a suite runs it under, the
# suite steps at this fraction of that limit: the paper's DT = 2e-6 s over the critical
# step of its engine-equivalent bed, 3.06e-6 s (`bedload check` of that bed)
STEP_FRACTION = 0.65


def physics(base: Scene | None) -> Scene:
    """The scene whose physics a suite uses: the base, or Table 1's."""
    return TABLE1 if base is None else base


def step(base: Scene | None, paper_dt: float) -> float:
    """The time step of a suite's bed: the one the suite chose for the paper, or the
    scene's own."""
    return paper_dt if base is None else base.time.dt


def within_limits(scene: Scene, base: Scene | None) -> Scene:
    """A suite's scene of the setup, at the scene's own dt where the check passes it
    under every law the suite runs (bedload.crosscheck.variants: the engine-equivalent
    law spins a sphere, whose lighter spin may lower the limit), else at STEP_FRACTION
    of the tightest limit. The paper's scenes are returned as they are."""
    if base is None:
        return scene
    checks = [verdict(variant(scene, v)) for v in VARIANTS]
    if all(ok for ok, _ in checks):
        return scene
    tightest = min(float(worst["dt_crit"]) for _, worst in checks)
    return scene.replace(**{"time.dt": STEP_FRACTION * tightest})


def step_gap(ctx, scene: Scene):
    """Record where a suite steps its scene at another dt than the setup's own."""
    if ctx.base is not None and scene.time.dt != ctx.base.time.dt:
        ctx.gap(ctx.suite, "the scene's time step", f"dt = {ctx.base.time.dt:g} s is past "
                f"the check's critical step under a law the suite runs: its runs step at "
                f"{scene.time.dt:.3g} s ({STEP_FRACTION:g} of the tightest limit)")


def layers(base: Scene | None, size: int) -> int:
    """Loose layers of a suite's bed: its own size for the paper; for a scene, its bed's
    layers, at most the suite's size (a configuration's cost stays the suite's)."""
    return size if base is None else min(size, base.bed.layers)


def bed(base: Scene | None, **changes) -> Scene:
    """A bed of the setup's grains and contacts with `changes` (dotted keys; None unsets
    a key, as in Scene.replace)."""
    return physics(base).without_bodies().replace(**changes)


def still_bed(base: Scene | None, size: int, dt: float, **changes) -> Scene:
    """The setup's bed of `layers(base, size)` loose layers at `step(base, dt)`, packed
    in still water (or dry, where the scene has no fluid): no flow, no turbulence."""
    return bed(base, **{"bed.layers": layers(base, size), "fluid.shields": 0.0,
                        "fluid.shear_velocity": None, "turbulence.enabled": False,
                        "time.dt": step(base, dt), **changes})


def bodies(base: Scene | None, placed, **changes) -> Scene:
    """An explicit-body scene of the setup's physics: the bodies `placed` and `changes`
    (dotted keys; None unsets a key, e.g. fluid.shields where fluid.shear_velocity sets
    the flow)."""
    return physics(base).without_bodies().with_bodies(placed, **changes)


def load(path) -> Scene:
    """The scene of `--scene FILE` (a file, or a shipped scene by name, as `bedload run`
    takes it); a bad file is a SceneError of one line."""
    return load_scene(resolve_scene(path))


def describe(base: Scene | None, path=None) -> dict:
    """summary.json's `setup`: the scene's file and hash, or the paper's."""
    if base is None:
        return dict(scene=None, hash=None, what="the paper's (Table 1 and each suite's "
                                                "scenes)")
    return dict(scene=str(path) if path is not None else None, hash=base.hash,
                what=f"the scene {Path(str(path)).name if path is not None else base.hash}")
