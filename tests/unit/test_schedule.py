"""The run's schedule (bedload.schedule): the stages and frame steps that the native
driver and the engines' plan both read."""

from __future__ import annotations

import bedload
from bedload.engines.plan import plan
from bedload.schedule import PACKING, SHEARED, schedule
from support.scenes import explicit_scene


def bed(**dotted):
    return bedload.Scene().replace(**{"time.dt": 1e-5, "time.packing": 1e-3,
                                      "time.duration": 2.5e-3, "output.every": 4e-4,
                                      **dotted})


def test_a_bed_packs_then_is_sheared_and_saves_at_each_stage_end():
    s = schedule(bed())
    assert [(st.name, st.steps, st.first) for st in s.stages] == [(PACKING, 100, 0),
                                                                  (SHEARED, 250, 100)]
    assert s.every == 40
    assert s.frame_steps() == [0, 40, 80, 100, 140, 180, 220, 260, 300, 340, 350]
    assert s.frame_time(0) == -1e-3 and s.frame_time(100) == -1e-3 + 100 * 1e-5
    assert s.frame_time(140) == 40 * 1e-5
    assert (s.n_pack, s.n_shear, s.n_total) == (100, 250, 350)


def test_bodies_and_a_bed_without_packing_have_the_sheared_stage_alone():
    for scene in (bed(**{"time.packing": 0.0}),
                  explicit_scene([dict(x=0.01, y=0.01), dict(x=0.02, y=0.01)])):
        s = schedule(scene)
        assert [st.name for st in s.stages] == [SHEARED] and s.n_pack == 0
        assert s.frame_steps()[0] == 0 and s.frame_time(0) == 0.0


def test_the_chunks_between_frames_are_the_frame_steps():
    s = schedule(bed())
    steps = [0]
    for stage in s.stages:
        for ran in s.chunks(stage):
            steps.append(steps[-1] + ran)
    assert steps == s.frame_steps()


def test_the_engines_plan_holds_the_scenes_schedule():
    scene = bed()
    assert plan(scene).schedule == schedule(scene)
