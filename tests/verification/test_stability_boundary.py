"""The stability boundary located, not bracketed: suite 5's bisection run on the native
model for the modes of a few grains in persistent contact, against what bedload.stability
predicts (docs/crosscheck.md, suite 5). The closed form of those modes:
dt_crit = 2 / omega (sqrt(1 + zeta^2) - zeta), omega^2 = 4 kn / m for the ring's
alternating mode (each grain on two springs) and kn / m for a grain on a fixed grain."""

from __future__ import annotations

import math
import time

import pytest

from bedload.crosscheck.context import Job, run_job
from bedload.crosscheck.stiffness import (KN, TOL, Column, column_scene, locate, observe,
                                          predicted, scene_at, time_limit)


def closed_form(col: Column) -> float:
    scene = column_scene(col)
    m, eta = scene.mass, scene.contact.eta_n
    k = 4.0 * KN if col.mode == "ring" else KN
    omega = math.sqrt(k / m)
    # the ring's alternating mode: two dashpots on each grain as two springs
    zeta = (4.0 * eta if col.mode == "ring" else eta) / (2.0 * m * omega)
    return 2.0 / omega * (math.sqrt(1.0 + zeta * zeta) - zeta)


@pytest.mark.parametrize("col", [Column("ring", 0.1, "n/a"), Column("fixed", 0.5, "n/a")],
                         ids=lambda c: c.name)
def test_native_boundary_is_the_checks_prediction_to_two_percent(col, tmp_path):
    base = column_scene(col)
    dt_crit, row = predicted(base)
    assert dt_crit == pytest.approx(closed_form(col), rel=1e-9), row
    runs = []

    def kind_at(dt):
        scene = scene_at(col, dt, base)
        o = run_job(Job(col.name, scene, "native", True, time_limit(scene)),
                    tmp_path / f"run{len(runs)}")
        runs.append(o)
        return observe(o, True)[:2]

    start = time.perf_counter()
    b = locate(kind_at, dt_crit)
    wall = time.perf_counter() - start
    assert b.status == "located", b.runs
    assert b.hi / b.lo <= 1.0 + TOL
    # the check's linear limit holds: stable just below it, a blow-up just above
    assert b.lo <= dt_crit * (1.0 + TOL) and b.hi >= dt_crit / (1.0 + TOL), b.runs
    assert abs(b.observed / dt_crit - 1.0) <= TOL
    assert "mechanical energy growing" in b.evidence or "beyond the bound" in b.evidence
    assert wall < 60.0
