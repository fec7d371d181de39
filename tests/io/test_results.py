"""The result format: columns, chunking, partial files, locks."""

import time

import numpy as np
import pytest

import bedload
from bedload.errors import RunDirError
from bedload.native.run import NativeModel
from bedload.results import CONTACT_COLUMNS, FRAME_COLUMNS, SPRING_COLUMNS, ResultWriter
from support.scenes import shipped



@pytest.fixture(scope="module")
def collision(tmp_path_factory):
    out = tmp_path_factory.mktemp("r") / "c"
    return bedload.run(shipped("collision_pair"), out=out)


def test_columns_and_meta(collision):
    assert tuple(collision.frames.columns) == FRAME_COLUMNS  # no fluid: no drag columns
    assert tuple(collision.contacts.columns) == CONTACT_COLUMNS + SPRING_COLUMNS
    meta = collision.meta
    for key in ("engine", "engine_version", "steps", "dt", "wall_time_s", "scene_hash"):
        assert key in meta
    assert meta["status"] == "finished" and meta["steps"] == 10000
    assert meta["scene_hash"] == collision.scene.hash
    assert (collision.dir / "scene.toml").is_file()


def test_speed_leaves_out_the_kernels_compile_time(tmp_path, monkeypatch):
    """A first run on an empty cache spends seconds compiling its kernels: meta.json holds
    that apart (compile_s, the run's and each stage's), and ns_per_particle_step is of
    the stepping alone. A compile made slow by 0.5 s shows there and not in the speed."""
    advance = NativeModel.advance

    def slow_to_compile(self, n_steps, *args):
        if n_steps == 0:  # the dispatch that compiles or loads a stage's kernel
            time.sleep(0.5)
        return advance(self, n_steps, *args)

    monkeypatch.setattr(NativeModel, "advance", slow_to_compile)
    meta = bedload.run(shipped("collision_pair"), out=tmp_path / "c").meta
    assert meta["compile_s"] >= 0.5
    stepping = meta["wall_time_s"] - meta["compile_s"]
    assert meta["ns_per_particle_step"] == pytest.approx(
        1e9 * stepping / (meta["steps"] * meta["n_particles"]), rel=1e-2)
    sheared = meta["stages"]["sheared"]
    assert sheared["compile_s"] >= 0.5 and sheared["wall_s"] <= stepping


def test_touched_and_ncontact_and_force_pairing(collision):
    f, c = collision.frames, collision.contacts
    during = f[f["ncontact"] > 0]
    assert set(during["id"]) == {0, 1} and during["touched"].all()
    # the contact force on i is along -n: i = 0 sits left of j = 1, so fx < 0 on it
    assert (c["fx"] < 0).all() and np.allclose(c["fn"], -c["fx"])
    assert (c["overlap"] > 0).all()


def test_partial_chunk_is_ignored(collision, tmp_path):
    import shutil
    copy = tmp_path / "copy"
    shutil.copytree(collision.dir, copy)
    (copy / "frames" / ".000099.npz.tmp123.npz").write_bytes(b"half a chunk")
    assert len(bedload.open_result(copy).frames) == len(collision.frames)


def test_lock_refuses_a_second_writer(tmp_path):
    scene = shipped("collision_pair")
    w = ResultWriter(tmp_path / "r", scene, {})
    with pytest.raises(RunDirError, match="in use by another run"):
        ResultWriter(tmp_path / "r", scene, {})
    w.close("finished")
    ResultWriter(tmp_path / "r", scene, {}).close("finished")


def test_not_a_run_directory(tmp_path):
    with pytest.raises(RunDirError, match="not a run directory"):
        bedload.open_result(tmp_path)
