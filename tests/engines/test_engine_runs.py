"""YADE and LIGGGHTS run a small bed through packing and a short sheared run, and their
results load like the native model's (docs/engines.md): same columns, same particles and
ids, the same frame times, the flow origin of bedload.placement.surface_origin, and a
packing that follows the native model's while no difference of the laws is at work.
"""

from __future__ import annotations

import numpy as np
import pytest

import bedload
from bedload.placement import surface_origin
from bedload.engines import EXTERNAL
from support.engines import need
from support.scenes import small_bed

pytestmark = pytest.mark.engine

# the engines' no-tension rule, a sphere's inertia: the law all three codes share
SHARED_LAW = {"contact.normal_rule": "clip", "particles.inertia": "sphere"}


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    return bedload.run(small_bed(**SHARED_LAW), out=tmp_path_factory.mktemp("native") / "run")


@pytest.fixture(scope="module", params=EXTERNAL)
def result(request, tmp_path_factory):
    need(request.param)
    out = tmp_path_factory.mktemp(request.param) / "run"
    return bedload.run(small_bed(**SHARED_LAW), engine=request.param, out=out)


def test_results_have_the_native_tables(result, native):
    for table in ("frames", "contacts", "energy"):
        ours, theirs = getattr(result, table), getattr(native, table)
        assert list(ours.columns) == list(theirs.columns), table
        assert dict(ours.dtypes) == dict(theirs.dtypes), table
    assert len(result.contacts) > 0


def test_every_frame_holds_every_particle(result, native):
    f, g = result.frames, native.frames
    assert np.array_equal(np.unique(f["t"]), np.unique(g["t"]))
    assert (f.groupby("t")["id"].apply(list) == g.groupby("t")["id"].apply(list)).all()
    assert np.array_equal(f["fixed"], g["fixed"])
    assert result.meta["n_particles"] == native.meta["n_particles"] == 11


def test_flow_origin_is_the_packed_surface(result):
    packed = result.frame(0.0)
    raw = packed["y"].to_numpy() + result.meta["y_origin"]
    origin = surface_origin(raw, packed["fixed"].to_numpy(), result.scene)
    assert result.meta["y_origin"] == pytest.approx(origin, abs=1e-12)


def test_packing_follows_the_native_model(result, native):
    """Until the grains slide the three codes integrate the same law: positions at the
    end of packing agree far below a micrometre."""
    for t in (-0.01, 0.0):
        a, b = result.frame(t), native.frame(t)
        assert np.abs(a["y"].to_numpy() - b["y"].to_numpy()).max() < 1e-9
        assert np.abs(a["x_unwrapped"].to_numpy() - b["x_unwrapped"].to_numpy()).max() < 1e-9
    assert result.meta["y_origin"] == pytest.approx(native.meta["y_origin"], abs=1e-9)


def test_run_directory_keeps_input_log_and_meta(result):
    meta = result.meta
    assert meta["status"] == "finished"
    assert meta["engine"] in EXTERNAL and meta["engine_version"]
    assert meta["wall_time_s"] > 0 and meta["steps"] == 15000
    for name in meta["inputs"] + [meta["log"], "scene.toml", "frames.dump"]:
        assert (result.dir / name).is_file(), name
    assert "bedload-engine-done" in (result.dir / meta["log"]).read_text()
    assert meta["packing"]["duration"] == 0.02


def test_drag_is_recorded_in_the_sheared_run(result):
    sheared = result.frames[(result.frames["t"] > 0) & ~result.frames["fixed"]]
    assert np.isfinite(sheared[["fdx", "fdy"]].to_numpy()).all()
    assert (sheared["fdx"].abs() > 0).any()
