"""`bedload sweep` with two seeds and an engine: each seed is its own run, and the
sweep's error of a seed mean covers both the runs' errors and the seeds' spread."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from bedload.sweep import sweep
from support.engines import need

pytestmark = pytest.mark.engine


def test_two_seeds_in_native_and_yade(tmp_path):
    need("yade")
    out = sweep(tmp_path / "s", cases=["paper_tau1.50"], seeds=2, engines=("native", "yade"),
                duration=0.05, packing=0.02, jobs=2, progress=False)
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 4 and (runs["status"] == "finished").all()
    transport = pd.read_csv(out / "transport.csv").set_index("engine")
    assert set(transport.index) == {"native", "yade"}
    for engine, row in transport.iterrows():
        own = [json.loads((out / "runs" / engine / "paper_tau1.50" / f"seed{k}" /
                           "analysis" / "transport.json").read_text()) for k in (1, 2)]
        q = [t["q_star"] for t in own]
        assert q[0] != q[1], engine  # two seeds are two realisations, not one run twice
        assert row["seeds"] == 2 and row["q_star"] == pytest.approx(sum(q) / 2, rel=1e-9)
        spread = abs(q[0] - q[1]) / math.sqrt(2.0)  # sd of two values
        assert row["q_star_seed_sd"] == pytest.approx(spread, rel=1e-6)
        # the larger of the runs' errors propagated and the spread over sqrt(n)
        assert row["q_star_err"] == pytest.approx(
            max(row["q_star_block_err"], spread / math.sqrt(2.0)), rel=1e-6)
