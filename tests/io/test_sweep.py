"""`bedload sweep` in a short configuration: the five paper cases through the native
model and the analysis, a killed sweep continued, the same sweep on a Dask cluster on the
loopback interface."""

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from bedload.sweep import CASES, SweepError, sweep

SHORT = dict(seeds=1, duration=0.05, packing=0.02)  # seconds: a test, not physics


@pytest.fixture(scope="module")
def five(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "five"
    return sweep(out, jobs=2, progress=False, **SHORT)


def test_five_cases_are_run_analysed_and_aggregated(five):
    runs = pd.read_csv(five / "runs.csv")
    assert sorted(runs["case"]) == sorted(CASES) and (runs["status"] == "finished").all()
    transport = pd.read_csv(five / "transport.csv")
    assert sorted(transport["shields"]) == [0.05, 0.25, 0.5, 1.5, 3.0]
    for row in transport.itertuples():  # one seed: the sweep's q* is its run's
        own = json.loads((five / "runs" / "native" / row.case / "seed1" / "analysis" /
                          "transport.json").read_text())
        assert row.q_star == pytest.approx(own["q_star"], rel=1e-9)
        assert row.formula_mpm >= 0 and row.seeds == 1
    for case in CASES:
        profile = pd.read_csv(five / "profiles" / "native" / f"{case}.csv")
        assert {"y_over_d", "number_density", "number_density_err", "up_over_ustar",
                "p_saltation_err", "seeds"} <= set(profile.columns)
    layers = pd.read_csv(five / "layers.csv")
    assert len(layers) == 5 * 4 * 2
    claims = pd.read_csv(five / "sweep_claims.csv")
    assert set(claims["engine"]) == {"native"}
    trend = claims[claims["id"] == "fig2_moving_layer_trend"].iloc[0]
    assert trend["cases_measured"] == "0.05 0.25 0.5 1.5 3"
    # one seed has no seed spread: no claim of it is decided, and the note says why
    assert trend["verdict"] in ("undecided", "not measured") and "one seed" in trend["note"]
    assert not claims["verdict"].isin(["holds", "does not hold"]).any()
    assert (five / "figures" / "fig8_transport.svg").is_file()
    assert json.loads((five / "sweep.json").read_text())["wall_time_s"] > 0


def test_other_settings_in_the_same_directory_are_refused(five):
    before = (five / "runs.csv").read_bytes()
    with pytest.raises(SweepError, match="another scene"):
        sweep(five, progress=False, **dict(SHORT, duration=0.06))
    assert (five / "runs.csv").read_bytes() == before


def test_a_killed_sweep_continues(tmp_path):
    out = tmp_path / "killed"
    args = ["--cases", "paper_tau1.50", "paper_tau3.00", "--seeds", "1", "--duration", "0.6",
            "--packing", "0.02", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "bedload.cli", "sweep", *args],
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    first = out / "runs" / "native" / "paper_tau1.50" / "seed1"
    second = out / "runs" / "native" / "paper_tau3.00" / "seed1"
    deadline = time.monotonic() + 120
    while not (second / "checkpoint.npz").is_file() or \
            not (first / "analysis" / "analysis.json").is_file():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the worst case: no chance to clean up
    proc.wait()
    kept = (first / "meta.json").read_bytes()
    assert json.loads((second / "meta.json").read_text())["status"] == "running"
    done = subprocess.run([sys.executable, "-m", "bedload.cli", "sweep", *args],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (first / "meta.json").read_bytes() == kept  # finished: not run again
    meta = json.loads((second / "meta.json").read_text())
    assert meta["status"] == "finished" and meta["resumed"] == 1
    runs = pd.read_csv(out / "runs.csv")
    assert (runs["status"] == "finished").all() and len(runs) == 2


def test_a_dask_cluster_on_the_loopback_gives_the_same_sweep(five, tmp_path):
    import distributed  # the test extra installs it: a missing one fails, not skips
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster:
        out = sweep(tmp_path / "dask", cases=CASES[3:], scheduler=cluster.scheduler_address,
                    progress=False, **SHORT)
    ours = pd.read_csv(out / "transport.csv").set_index("case")
    local = pd.read_csv(five / "transport.csv").set_index("case")
    for case in CASES[3:]:  # the same scenes and seeds run bit-identically anywhere
        assert ours.loc[case, "q_star"] == local.loc[case, "q_star"]


def test_without_distributed_the_scheduler_option_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if the extra were missing
    with pytest.raises(SweepError, match=r"optional extra 'cluster'"):
        sweep(tmp_path / "s", cases=CASES[:1], scheduler="tcp://127.0.0.1:1", progress=False,
              **SHORT)
