"""The sweep's aggregation over seeds, on constructed runs: the error of a seed mean
covers the seeds' scatter, each run's stationarity test is carried into transport.csv,
and a claim judged on one seed is undecided."""

import json

import numpy as np
import pandas as pd
import pytest

from bedload.analysis import analyze, write
from bedload.analysis.stats import seed_mean
from bedload.sweep import ONE_SEED, aggregate
from support.synthetic import D, scene, times, tracks, write_result


def test_the_error_of_a_seed_mean_is_the_larger_of_batches_and_spread():
    """Seeds 1.0, 2.0, 3.0 with batch errors 0.1: the spread over sqrt(3) (0.577) is the
    error, not sqrt(3 x 0.01) / 3 = 0.058 (the propagated error alone, the mutant);
    seeds that agree keep their batch error; one seed keeps its own."""
    mean, err, sd = seed_mean([1.0, 2.0, 3.0], [0.1, 0.1, 0.1])
    assert (mean, sd) == (2.0, 1.0) and err == pytest.approx(1.0 / np.sqrt(3))
    assert seed_mean([2.0, 2.01, 1.99], [0.1, 0.1, 0.1])[1] == pytest.approx(0.1 / np.sqrt(3))
    assert seed_mean([2.0], [0.1])[1] == 0.1 and np.isnan(seed_mean([2.0], [0.1])[2])
    assert seed_mean([1.0, 3.0], [np.nan, np.nan])[1] == pytest.approx(1.0)


def _run(root, case, tau, seed, drift=0.0):
    """A run of one grain at a seed's own speed under noise (drift: a rise over the run)."""
    t = times(1.0)
    rng = np.random.default_rng(seed)
    speed = 0.1 * seed + drift * t + rng.normal(0.0, 0.02, t.size)
    run_dir = root / "runs" / "native" / case / f"seed{seed}"
    result = write_result(run_dir, scene(**{"fluid.shields": tau}), t,
                          tracks(1, t.size, y=3 * D, vx=speed[None, :],
                                 x_unwrapped=np.cumsum(speed)[None, :] * 1e-3))
    a = analyze(result, t_from=0.0)
    write(a, run_dir / "analysis", figures=False)
    own = json.loads((run_dir / "analysis" / "transport.json").read_text())
    return dict(own, engine="native", case=case, shields=tau, seed=seed,
                run_dir=str(run_dir.relative_to(root)), status="finished", error="")


def test_aggregation_carries_scatter_stationarity_and_one_seed(tmp_path):
    records = [_run(tmp_path, "paper_tau1.50", 1.5, 1), _run(tmp_path, "paper_tau1.50", 1.5, 2),
               _run(tmp_path, "paper_tau1.50", 1.5, 3, drift=0.2),
               _run(tmp_path, "paper_tau3.00", 3.0, 1)]
    aggregate(tmp_path, records)
    tr = pd.read_csv(tmp_path / "transport.csv", keep_default_na=False).set_index("case")
    many = tr.loc["paper_tau1.50"]
    q = [r["q_star"] for r in records[:3]]
    assert float(many["q_star_err"]) == pytest.approx(np.std(q, ddof=1) / np.sqrt(3))
    assert float(many["q_star_err"]) > 3 * float(many["q_star_block_err"])
    assert int(many["stationary_seeds"]) == 2 and str(many["non_stationary_seeds"]) == "3"
    assert int(tr.loc["paper_tau3.00", "stationary_seeds"]) == 1
    m = pd.read_csv(tmp_path / "measurements.csv", keep_default_na=False)
    one = m[m["case"] == "paper_tau3.00"]
    assert (one["note"].str.contains(ONE_SEED, regex=False)).all()
    assert not m[m["case"] == "paper_tau1.50"]["note"].str.contains(ONE_SEED,
                                                                      regex=False).any()
    judged = pd.read_csv(tmp_path / "sweep_claims.csv", keep_default_na=False)
    at_3 = judged[judged["case"] == "3.00"]
    assert len(at_3) and set(at_3["verdict"]) <= {"undecided", "not measured",
                                                 "built into the model"}
    decided = at_3[at_3["verdict"] == "undecided"]
    assert decided["note"].str.contains("one seed").all()
