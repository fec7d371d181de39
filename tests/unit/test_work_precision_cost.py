"""Work-precision: the cost plotted is the marginal time where every point has one (an
engine's start-up is not the cost of its steps), the short timing run is the scene cut
stage by stage, and q* against dt is gathered from the sweeps that set time.dt."""

from __future__ import annotations

from types import SimpleNamespace

import pandas as pd
import pytest

from bedload import Scene
from bedload.campaign.work_precision import COLUMNS, shortened
from bedload.report.sections import work_precision as section


def test_the_plot_uses_the_marginal_time_only_where_every_point_has_one():
    table = pd.DataFrame(dict(wall_s=[0.42, 0.43], marginal_s=[0.002, 0.004]))
    assert section._cost(table)[0] == "marginal_s"
    # one run lost in the start-up's jitter: the whole wall time, said so on the axis
    jitter = table.assign(marginal_s=[0.002, float("nan")])
    column, label = section._cost(jitter)
    assert column == "wall_s" and "start-up included" in label
    assert section._cost(pd.DataFrame(dict(wall_s=[1.0])))[0] == "wall_s"


def test_the_short_timing_run_is_each_stage_cut():
    scene = Scene().replace(**{"time.dt": 1e-6, "time.packing": 0.01, "time.duration": 0.02,
                               "output.every": 1e-3})
    short = shortened(scene, 0.125)
    assert round(short.time.packing / 1e-6) == 1250
    assert round(short.time.duration / 1e-6) == 2500
    assert short.output.every <= short.time.duration
    assert {"marginal_s", "ns_per_particle_step", "timing_long_s", "timing_short_s"} <= \
        set(COLUMNS)


def test_q_star_against_dt_comes_from_the_sweeps_that_set_it(tmp_path):
    sweeps = []
    for dt, q in ((5e-7, 24.9), (1e-6, 24.6), (2e-6, 23.8)):
        where = tmp_path / f"dt-{dt:g}"
        where.mkdir()
        pd.DataFrame(dict(engine=["native"], case=["paper_tau1.50"], shields=[1.5], seeds=[5],
                          q_star=[q], q_star_err=[0.3])).to_csv(where / "transport.csv", index=False)
        sweeps.append((where, {"settings": {"time.dt": dt}}))
    # a sweep at the scene's own dt, and an engine run at one dt only: not a dt study
    other = tmp_path / "engines"
    other.mkdir()
    pd.DataFrame(dict(engine=["yade"], case=["paper_tau1.50"], shields=[1.5], seeds=[1],
                      q_star=[25.0], q_star_err=[0.5])).to_csv(other / "transport.csv", index=False)
    sweeps += [(other, {"settings": {"time.dt": 2e-6}}), (tmp_path, {"settings": {}})]
    study = section.dt_study(SimpleNamespace(sweeps=sweeps))
    assert list(study["dt"]) == [5e-7, 1e-6, 2e-6]
    assert set(study["code"]) == {"native"}
    assert list(study["q_star"]) == pytest.approx([24.9, 24.6, 23.8])
    bands = pd.DataFrame(dict(engine=["native"], shields=[1.5], q_min=[23.0], q_max=[26.0],
                              variants=[9]))
    blocks = section._dt_study(SimpleNamespace(sweeps=sweeps), bands)
    assert blocks[1].rows[0][:4] == ["paper_tau1.50", "native", "5e-07", "5"]
    assert blocks[1].rows[0][6] == "23 .. 26 (9 variants)"
    missing = section._dt_study(SimpleNamespace(sweeps=sweeps[3:]), bands)
    assert missing[0].kind == "missing" and "bedload validate --only sweep" in \
        missing[0].command


def test_a_case_long_enough_to_time_is_not_run_twice(monkeypatch, tmp_path):
    """The coarsest run of a case with TIMING_STEPS steps or more is the long timing run;
    a shorter case is lengthened and run for the timing (the mutant: always rerun)."""
    from bedload.campaign import work_precision as wp
    ran = []

    def fake_run(scene, engine, out, overwrite):
        ran.append(out.name)
        steps = round((scene.time.duration + scene.time.packing) / scene.time.dt)
        return SimpleNamespace(meta=dict(steps=steps, wall_time_s=1e-6 * steps))

    monkeypatch.setattr(wp, "run", fake_run)
    long = Scene().replace(**{"time.dt": 1e-6, "time.packing": 0.01, "time.duration": 0.02})
    meta = dict(steps=30000, wall_time_s=0.03)
    cost = wp.step_cost(long, "yade", tmp_path, meta)
    assert ran == ["short"]
    assert cost["timing_long_s"] == 0.03
    assert cost["ns_per_particle_step"] == pytest.approx(
        1e9 * (0.03 - 1e-6 * 3750) / ((30000 - 3750) * long.n_particles))
    ran.clear()
    short = long.replace(**{"time.packing": 0.001, "time.duration": 0.001})
    wp.step_cost(short, "yade", tmp_path, dict(steps=2000, wall_time_s=0.002))
    assert ran == ["long", "short"]
