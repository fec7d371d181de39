"""`bedload demo`: a short paper case end to end, with its figures and its report."""

from __future__ import annotations

import json
from pathlib import Path

from . import data
from .analysis import figures
from .analysis.transport import transport_rate
from .engines import run
from .report.build import build_report
from .report.campaign import analyze
from .scene import load_scene

DEMO_SCENE = "paper_tau1.50"


def demo(out: Path, duration: float = 1.0, overwrite: bool = True):
    """Run the paper's tau* = 1.5 case for `duration` s of sheared flow, draw it and write
    its validation report (report.html)."""
    scene = load_scene(data.scene_path(DEMO_SCENE)).replace(**{"time.duration": duration})
    out.mkdir(parents=True, exist_ok=True)
    result = run(scene, engine="native", out=out / "run", overwrite=overwrite, progress=True)
    paths = [figures.snapshots(result, out / "snapshots.png"),
             figures.trajectories(result, out / "trajectories.png"),
             figures.packing_energy(result, out / "energy.png")]
    summary = dict(scene=DEMO_SCENE, duration_s=duration, q_star=transport_rate(result),
                   packing=result.meta.get("packing"),
                   ns_per_particle_step=result.meta.get("ns_per_particle_step"))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    # the analysis where this bedload has `bedload analyze`; the report says what it lacks
    analyze(result.dir, out / "analyze.log")
    report = build_report([out], out / "report.html")
    return [result.dir, *paths, out / "summary.json", report]
