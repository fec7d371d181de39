"""`bedload analyze` works unchanged on a YADE and a LIGGGHTS result: the same files,
the same columns as for the native model, the drag and collision profiles measured."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

import bedload
from bedload.engines import EXTERNAL
from support.engines import need
from support.scenes import small_bed

pytestmark = pytest.mark.engine

SCENE = {"time.duration": 0.03}  # the small bed sheared for 30 frames


def analyze(run_dir, out):
    proc = subprocess.run([sys.executable, "-m", "bedload.cli", "analyze", str(run_dir),
                           "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "q* = " in proc.stdout
    return out


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    root = tmp_path_factory.mktemp("native")
    result = bedload.run(small_bed(**SCENE), out=root / "run")
    return analyze(result.dir, root / "analysis")


@pytest.mark.parametrize("engine", EXTERNAL)
def test_analyze_reads_an_engine_result_unchanged(engine, native, tmp_path):
    need(engine)
    result = bedload.run(small_bed(**SCENE), engine=engine, out=tmp_path / "run")
    out = analyze(result.dir, tmp_path / "analysis")
    for name in ("profiles", "modes", "segments", "collisions", "claims", "measurements"):
        ours, theirs = pd.read_csv(out / f"{name}.csv"), pd.read_csv(native / f"{name}.csv")
        assert list(ours.columns) == list(theirs.columns), name
    profiles = pd.read_csv(out / "profiles.csv")
    assert profiles["fdx_mean"].notna().any()  # the engine's fluid force is in its frames
    loose = (profiles["number_density"] * 0.5 * 3).sum()  # n integrates to the loose grains
    assert loose == pytest.approx(8, rel=1e-9)
    assert set(pd.read_csv(out / "collisions.csv")["method"]) == {"contacts"}
    transport = json.loads((out / "transport.json").read_text())
    assert {"q_star", "q_star_err", "q_star_crossings", "q_star_crossings_err", "t_from",
            "t_to", "block_s"} <= set(transport)
    assert (out / "figures" / "fig6_velocity.png").is_file()
    assert (out / "figures" / "fig6_velocity.svg").is_file()
