"""A blow-up in an engine is read from the engine's own record (crosscheck.evidence): the
small bed of suite 5 at twice its critical step. LIGGGHTS drops the grains that fly out
of its box and its thermo table says so; the YADE script stops itself at the speed bound
with its own line (before, it stepped the diverged state on until its time limit).
At half the step neither shows anything and the run finishes."""

from __future__ import annotations

import pytest

from bedload.crosscheck.context import Job, run_job
from bedload.crosscheck.evidence import classify
from bedload.crosscheck.stiffness import Column, map_scene, time_limit
from support.engines import need

pytestmark = pytest.mark.engine

BED = Column("bed", 0.1, "sphere")
WORDS = {"liggghts": "liggghts log: atoms lost from the box",
         "yade": "yade log: bedload-engine-blow-up: speed"}


@pytest.mark.parametrize("code", ["liggghts", "yade"])
def test_an_engine_blow_up_is_read_from_its_log(code, tmp_path):
    need(code)
    scene = map_scene(BED, 2.0)
    o = run_job(Job("x", scene, code, True, time_limit(scene)), tmp_path / code)
    assert o.status == "failed"  # the engine stopped: EngineError, not a time-out
    kind, evidence = classify(o)
    assert kind == "blew-up" and evidence.startswith(WORDS[code]), evidence


@pytest.mark.parametrize("code", ["liggghts", "yade"])
def test_a_sound_engine_run_finishes(code, tmp_path):
    need(code)
    scene = map_scene(BED, 0.5)
    o = run_job(Job("x", scene, code, True, None), tmp_path / code)
    assert classify(o) == ("finished", "")
