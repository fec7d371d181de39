"""`bedload demo`: a short paper case end to end: run, analysis, figures, report."""

from __future__ import annotations

import json
from pathlib import Path

from . import data
from .analysis import analyze, figures, write
from .engines import run
from .report.build import build_report
from .scene import load_scene

DEMO_SCENE = "paper_tau1.50"


def demo(out: Path, duration: float = 1.0, overwrite: bool = True):
    """Run the paper's tau* = 1.5 case for `duration` s of sheared flow, analyse it into
    out/run/analysis (tables and the paper's figures), draw the packing stage and write
    its validation report (report.html)."""
    scene = load_scene(data.scene_path(DEMO_SCENE)).replace(**{"time.duration": duration})
    out.mkdir(parents=True, exist_ok=True)
    result = run(scene, out=out / "run", overwrite=overwrite, progress=True)
    analysis = analyze(result)
    written = write(analysis, result.dir / "analysis")
    energy = figures.packing_energy(result, out / "energy.png")
    t = analysis.transport
    summary = dict(scene=DEMO_SCENE, duration_s=duration, q_star=t["q_star"],
                   q_star_err=t["q_star_err"], t_from=t["t_from"], t_to=t["t_to"],
                   packing=result.meta.get("packing"),
                   ns_per_particle_step=result.meta.get("ns_per_particle_step"),
                   compile_s=result.meta.get("compile_s"))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    report = build_report([out], out / "report.html")
    return [result.dir, *[p for p in written if p.suffix == ".png"], *energy,
            out / "summary.json", report]
