"""Two results compared bin by bin: differences, combined errors, z-scores, summary."""

import math

import numpy as np
import pandas as pd
import pytest

from bedload.analysis.compare import (compare_profiles, compare_scalars, compare_transport,
                                      error_columns, summarize)


def table(y, **columns):
    return pd.DataFrame(dict(y_over_d=y, **columns))


def test_z_scores_and_summary_on_known_inputs():
    a = table([0.25, 0.75, 1.25, 1.75], n=[1.0, 2.0, 3.0, np.nan], n_err=[0.3, 0.4, 0.0, 0.1],
              grains=[1, 2, 3, 4])
    b = table([0.75, 1.25, 1.75, 2.25], n=[1.0, 3.0, 1.0, 5.0], n_err=[0.3, 0.0, 0.1, 0.1])
    assert error_columns(a) == ["n"]
    bins = compare_profiles(a, b)
    assert list(bins["y_over_d"]) == [0.75, 1.25, 1.75]  # bins both tables hold
    row = bins.iloc[0]
    assert row["diff"] == 1.0 and row["err"] == pytest.approx(0.5)
    assert row["z"] == pytest.approx(2.0)
    assert not bins.iloc[1]["valid"]  # no error on either side: no z
    assert not bins.iloc[2]["valid"]  # a NaN value
    s = summarize(bins).iloc[0]
    assert (s["bins"], s["ndof"], s["chi2"], s["max_abs_z"], s["y_max_z"]) == (3, 1, 4.0, 2.0, 0.75)
    floored = compare_profiles(a, b, floor={"n": 0.0})
    assert floored["z"].iloc[0] == pytest.approx(2.0)
    with_floor = compare_profiles(a, b, floor={"n": math.sqrt(0.75)})
    assert with_floor["err"].iloc[0] == pytest.approx(1.0) and with_floor["valid"].iloc[1]


def test_scalars_and_transport():
    c = compare_scalars(10.0, 0.3, 9.0, 0.4)
    assert (c["diff"], c["err"], c["z"]) == (1.0, pytest.approx(0.5), pytest.approx(2.0))
    assert math.isnan(compare_scalars(1.0, 0.0, 1.0, 0.0)["z"])
    t = dict(q_star=20.0, q_star_err=0.3, q_star_crossings=21.0, q_star_crossings_err=0.4)
    u = dict(q_star=19.0, q_star_err=0.4, q_star_crossings=21.0, q_star_crossings_err=0.3)
    rows = compare_transport(t, u).set_index("quantity")
    assert rows.loc["q_star", "z"] == pytest.approx(2.0) and rows.loc["q_star_crossings", "z"] == 0
