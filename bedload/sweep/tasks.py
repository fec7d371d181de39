"""A sweep's tasks: the runs of its cases, seeds and engines, each a Task with its resolved
scene and run directory (OUT/runs/ENGINE/CASE/seedN)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .. import data
from ..engines import NAMES, NATIVE
from ..errors import BedloadError, SceneError
from ..scene import Scene, load_scene

CASES = ("paper_tau0.05", "paper_tau0.25", "paper_tau0.50", "paper_tau1.50", "paper_tau3.00")


class SweepError(BedloadError):
    """A sweep cannot start or continue as asked."""


@dataclass(frozen=True)
class Task:
    """One run of a sweep: the resolved scene (as a dict: it travels to other processes)
    and where it goes."""

    engine: str
    case: str
    seed: int
    scene: dict
    run_dir: str
    t_from: float | None

    @property
    def key(self) -> str:
        return f"{self.engine}/{self.case}/seed{self.seed}"


def case_scene(case: str, engine: str, seed: int, duration=None, packing=None,
               settings: dict | None = None) -> Scene:
    """The scene of one run: the shipped case with the sweep's seed, duration, packing
    and settings, recording what the collision profile needs (the native model's own
    count where it has one, else the contacts at the saved frames)."""
    changes = {"run.seed": seed, **(settings or {})}
    if duration is not None:
        changes["time.duration"] = duration
    if packing is not None:
        changes["time.packing"] = packing
    scene = load_scene(data.scene_path(case)).replace(**changes)
    if engine == NATIVE:
        try:
            return scene.replace(**{"output.collisions": True})
        except SceneError:
            pass  # a model without the kernel's count: the contacts give a lower bound
    return scene.replace(**{"output.contacts": True})


def tasks(out: Path, cases=CASES, seeds: int = 2, engines=(NATIVE,), duration=None,
          packing=None, settings: dict | None = None, t_from=None) -> list[Task]:
    for engine in engines:
        if engine not in NAMES:
            raise SweepError(f"unknown engine '{engine}' (choose from {', '.join(NAMES)})")
    if seeds < 1:
        raise SweepError(f"--seeds {seeds}: a sweep needs one seed at least")
    found = []
    for engine in engines:
        for case in cases:
            for seed in range(1, seeds + 1):
                scene = case_scene(case, engine, seed, duration, packing, settings)
                run_dir = out / "runs" / engine / case / f"seed{seed}"
                found.append(Task(engine, case, seed, scene.to_dict(), str(run_dir), t_from))
    return found


def check_same_sweep(out: Path, tasks):
    """A run directory made with another scene (other settings) is refused, never
    overwritten."""
    for task in tasks:
        meta = read_meta(Path(task.run_dir))
        if meta and meta.get("scene_hash") != Scene.from_dict(task.scene).hash:
            raise SweepError(f"{task.run_dir} holds a run of another scene (other sweep "
                             f"settings); give this sweep another --out")


def read_meta(run_dir: Path) -> dict:
    """A run directory's meta.json; {} where it has none (or a damaged one)."""
    import json
    try:
        return json.loads((run_dir / "meta.json").read_text())
    except (FileNotFoundError, ValueError):
        return {}
