"""The schedule of a run: its stages and the steps at which it saves frames.

One function of the scene that the native model's driver and the engines' plan both
read: a cross-code comparison holds only while every code steps the same stages and
saves its frames at the same steps.

A bed scene packs in still water (time.packing) before the sheared run; an explicit-body
scene has no packing stage. A frame is saved at the start of the run, every
output.every from the start of each stage and at the end of each stage. Time is t = 0 at
the start of the sheared run, so the packing's frames have t in [-time.packing, 0].
"""

from __future__ import annotations

from dataclasses import dataclass

from .scene import Scene

PACKING, SHEARED = "packing", "sheared"


@dataclass(frozen=True)
class Stage:
    name: str  # PACKING or SHEARED
    t_start: float  # s: the time at its start
    steps: int
    first: int  # the run's steps before it

    @property
    def still(self) -> bool:
        """Still water: the packing settles the bed before the flow starts."""
        return self.name == PACKING


@dataclass(frozen=True)
class Schedule:
    dt: float
    every: int  # steps between frames within a stage
    stages: tuple[Stage, ...]

    @property
    def n_pack(self) -> int:
        """Steps of the packing stage (0: none)."""
        return self.stages[0].steps if self.stages[0].name == PACKING else 0

    @property
    def n_shear(self) -> int:
        return self.stages[-1].steps

    @property
    def n_total(self) -> int:
        return self.n_pack + self.n_shear

    def chunks(self, stage: Stage, done: int = 0):
        """The steps of `stage` from `done` on, as the runs between its frames: a frame
        is saved after each."""
        while done < stage.steps:
            ran = min(self.every, stage.steps - done)
            yield ran
            done += ran

    def frame_steps(self) -> list[int]:
        """The steps of the run after which a frame is saved (0: the start)."""
        steps = [0]
        for s in self.stages:
            at = s.first
            for ran in self.chunks(s):
                at += ran
                steps.append(at)
        return steps

    def time(self, stage: Stage, done: int) -> float:
        """The time after `done` steps of `stage`, counted from the stage's start."""
        return stage.t_start + done * self.dt

    def frame_time(self, step: int) -> float:
        """The time after `step` steps of the run: a stage's last step is its end, the
        time of the first stage it ends."""
        for s in self.stages:
            if step <= s.first + s.steps:
                return self.time(s, step - s.first)
        raise ValueError(f"step {step} is past the schedule's {self.n_total}")


def schedule(scene: Scene) -> Schedule:
    """The stages of a run of `scene` and its frame interval in steps."""
    dt = scene.time.dt
    stages = []
    if not scene.explicit and scene.time.packing > 0:
        stages.append(Stage(PACKING, -scene.time.packing, round(scene.time.packing / dt), 0))
    first = stages[0].steps if stages else 0
    stages.append(Stage(SHEARED, 0.0, round(scene.time.duration / dt), first))
    return Schedule(dt=dt, every=max(1, round(scene.output.every / dt)), stages=tuple(stages))
