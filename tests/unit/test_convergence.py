"""The convergence study's conclusions from synthetic tables with known answers: the
recommended width, whether a deeper bed changes q*, the lowest layer's speed; and the
stage's table from sweeps as `bedload sweep` writes them."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bedload.analysis.convergence import bottom_speed, depth_effect, recommended_width
from bedload.campaign.stages import convergence_table
from bedload.report.inputs import CONVERGENCE_COLUMNS


def rows(study, case, key, settings, q, err=0.1, **other):
    out = []
    for value, qs in zip(settings, q):
        row = dict(study=study, case=case, shields=1.5, columns=5, layers=14, seeds=4,
                   q_star=qs, q_star_err=err, rel_err=err / qs, err_ok=err / qs < 0.03,
                   non_stationary_seeds="", u_bottom_over_ustar=0.01,
                   u_bottom_over_ustar_err=0.001)
        row.update({key: value}, **other)
        out.append(row)
    return out


def test_the_recommended_width_is_the_narrowest_agreeing_with_every_wider_one():
    """q* 20, 23.0, 23.9, 24.0 (errors 0.1): 5 and 10 columns are off by more than two
    combined errors (0.28), 20 agrees: 20. Mutant: the narrowest agreeing with the widest
    alone would take 10 where it agrees and 20 does not; the rule walks down from the
    widest and stops at the first that disagrees."""
    width = pd.DataFrame(rows("width", "paper_tau1.50", "columns", [5, 10, 20, 40],
                              [20.0, 23.0, 23.9, 24.0]))
    found = recommended_width(width).iloc[0]
    assert (found["widest"], found["recommended"]) == (40, 20)
    # 10 agrees with 40 but 20 does not: the recommendation stays at 40
    chance = pd.DataFrame(rows("width", "paper_tau1.50", "columns", [5, 10, 20, 40],
                               [20.0, 24.0, 23.0, 24.0]))
    assert recommended_width(chance).iloc[0]["recommended"] == 40
    every = pd.DataFrame(rows("width", "paper_tau1.50", "columns", [5, 10, 20, 40],
                              [24.1, 24.0, 23.9, 24.0]))
    assert recommended_width(every).iloc[0]["recommended"] == 5


def test_a_deeper_bed_that_changes_q_star_says_the_layer_reaches_the_fixed_row():
    deep = pd.DataFrame(rows("depth", "paper_tau3.00", "layers", [14, 21, 28],
                             [40.0, 45.0, 46.0]))
    effect = depth_effect(deep).iloc[0]
    assert effect["change"] == pytest.approx(6.0)
    assert effect["change_err"] == pytest.approx(0.1 * math.sqrt(2))
    assert bool(effect["reaches_fixed_row"])
    same = pd.DataFrame(rows("depth", "paper_tau0.50", "layers", [14, 21, 28],
                             [7.4, 7.5, 7.45]))
    assert not bool(depth_effect(same).iloc[0]["reaches_fixed_row"])


def test_the_lowest_layer_speed_is_the_number_weighted_mean_within_one_d_of_it():
    """Bins at y = -12 .. 0 d; the lowest holding grains at -11 d: the bins at -11 and
    -10.5 (within 1 d) weighted 1 and 3. Mutants: the unweighted mean, the lowest bin
    alone, an empty bin counted."""
    y = np.arange(-12.0, 0.01, 0.5)
    n = np.where(y < -11.0, 0.0, 1.0)
    n[y == -10.5] = 3.0
    u = np.where(y == -11.0, 0.02, 0.1)
    u[y < -11.0] = 5.0  # no grains there: never counted
    profile = pd.DataFrame(dict(y_over_d=y, number_density=n, up_over_ustar=u,
                                up_over_ustar_err=0.01))
    speed, err = bottom_speed(profile)
    assert speed == pytest.approx((1 * 0.02 + 3 * 0.1) / 4)
    assert err == pytest.approx(math.sqrt(1 + 9) * 0.01 / 4)
    assert speed != pytest.approx((0.02 + 0.1) / 2) and speed != pytest.approx(0.02)


def test_the_stage_table_reads_each_sweep_and_counts_the_own_width_in_the_depth_study(
        tmp_path):
    def sweep(name, case, q):
        folder = tmp_path / name
        (folder / "profiles" / "native").mkdir(parents=True)
        pd.DataFrame(dict(engine=["native"], case=[case], shields=[1.5], seeds=[4],
                          q_star=[q], q_star_err=[1.0], non_stationary_seeds=[""])).to_csv(
            folder / "transport.csv", index=False)
        pd.DataFrame(dict(y_over_d=[-11.0, -10.0], number_density=[1.0, 1.0],
                          up_over_ustar=[0.01, 0.2], up_over_ustar_err=[0.001, 0.01])).to_csv(
            folder / "profiles" / "native" / f"{case}.csv", index=False)
    case = "paper_tau1.50"
    sweep("width-5", case, 24.0)
    sweep("width-10", case, 25.0)
    sweep("layers-x2/" + case, case, 26.0)
    tables = [dict(name="width-5", set={"bed.columns": 5}),
              dict(name="width-10", set={"bed.columns": 10}),
              dict(name="layers-x2/" + case, set={"bed.layers": 28}),
              dict(name="width-20", set={"bed.columns": 20})]  # not run: left out
    table = convergence_table(tmp_path, tables, [case])
    assert list(table.columns) == list(CONVERGENCE_COLUMNS)
    assert list(zip(table["study"], table["columns"], table["layers"])) == [
        ("width", 5, 14), ("depth", 5, 14), ("width", 10, 14), ("depth", 5, 28)]
    assert table["rel_err"].iloc[0] == pytest.approx(1.0 / 24.0)
    assert not table["err_ok"].iloc[0]  # 4 %, above the 3 % target
    assert table["u_bottom_over_ustar"].iloc[0] == pytest.approx(0.01)
    # the width sweep of a case outside the depth study is the width study's alone
    assert list(convergence_table(tmp_path, tables[:1], [])["study"]) == ["width"]
