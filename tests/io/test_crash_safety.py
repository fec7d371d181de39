"""Nothing lost: a killed run keeps whole chunks and resumes bit-identically; Ctrl-C
checkpoints; a finished or busy directory is not overwritten by accident."""

import os
import random
import signal
import subprocess
import sys
import time

import pytest

import bedload
from bedload.errors import RunDirError
from support.scenes import shipped



@pytest.fixture(scope="module")
def short_scene(tmp_path_factory):
    """A sheared paper bed that runs ~2 s: long enough to be killed in the middle."""
    scene = shipped("paper_tau1.50").replace(**{
        "time.packing": 0.05, "time.duration": 0.6, "time.dt": 2e-6, "output.contacts": True})
    path = tmp_path_factory.mktemp("scene") / "s.toml"
    scene.save(path)
    full = bedload.run(scene, out=path.parent / "full")
    return scene, path, full


def _start(path, out, *extra):
    return subprocess.Popen([sys.executable, "-m", "bedload.cli", "run", str(path), "--out",
                             str(out), *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _wait_for_chunks(out, proc, count=2, limit=60.0):
    start = time.time()
    while time.time() - start < limit and proc.poll() is None:
        if (out / "checkpoint.npz").exists() and \
                len(list((out / "frames").glob("[0-9]*.npz"))) >= count:
            return True
        time.sleep(0.05)
    return False


def _resume(out):
    return subprocess.run([sys.executable, "-m", "bedload.cli", "run", "--resume", str(out)],
                          capture_output=True, text=True)


def _same(a, b):
    for name in ("frames", "contacts", "energy"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.equals(y), name


@pytest.mark.parametrize("attempt", range(2))
def test_sigkill_keeps_whole_chunks_and_resume_is_bit_identical(short_scene, tmp_path,
                                                                attempt):
    """Killed at a random moment after its first checkpoint: mid-step, mid-frame or
    mid-write, whatever the moment happens to catch. A run that finished before the kill
    reached it is started again with a shorter wait, so the test never ends without a
    kill to check."""
    scene, path, full = short_scene
    for tries in range(6):
        out = tmp_path / f"killed{tries}"
        proc = _start(path, out)
        assert _wait_for_chunks(out, proc, count=1), "the run ended before it could be killed"
        time.sleep(random.uniform(0.0, 0.4 / 2**tries))
        proc.kill()
        proc.wait()
        partial = bedload.open_result(out)
        if partial.meta["status"] != "finished":
            break
    assert partial.meta["status"] == "running"  # it never closed
    n = len(partial.frames)
    assert 0 < n < len(full.frames)
    assert partial.frames.equals(full.frames.iloc[:n].reset_index(drop=True))
    done = _resume(out)
    assert done.returncode == 0, done.stderr
    resumed = bedload.open_result(out)
    assert resumed.meta["status"] == "finished" and resumed.meta["resumed"] == 1
    assert resumed.meta["steps"] == full.meta["steps"]
    _same(resumed, full)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_checkpoints_and_resumes(short_scene, tmp_path, sig):
    """Ctrl-C, or a scheduler's SIGTERM: a checkpoint, a clean exit, an exact resume."""
    scene, path, full = short_scene
    out = tmp_path / "interrupted"
    proc = _start(path, out)
    assert _wait_for_chunks(out, proc, count=1)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "Traceback" not in err and f"bedload run --resume {out}" in err
    assert bedload.open_result(out).meta["status"] == "interrupted"
    assert not (out / ".lock").exists()
    assert _resume(out).returncode == 0
    _same(bedload.open_result(out), full)


def test_a_deposition_interrupted_in_its_packing_resumes_bit_identically(tmp_path):
    """A deposition is a packing like any other: stopped before its grains have come to
    rest, it checkpoints, and the resumed run ends as the one never stopped."""
    scene = shipped("paper_tau1.50").replace(**{
        "bed.preparation": "deposition", "time.packing": 0.974, "time.duration": 0.01,
        "time.dt": 2e-6})
    path = scene.save(tmp_path / "s.toml")
    full = bedload.run(scene, out=tmp_path / "full")
    out = tmp_path / "interrupted"
    proc = _start(path, out)
    assert _wait_for_chunks(out, proc, count=1)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert proc.returncode == 130
    stopped = bedload.open_result(out)
    assert stopped.meta["status"] == "interrupted" and stopped.frames["t"].max() < 0
    assert _resume(out).returncode == 0
    _same(bedload.open_result(out), full)


def test_finished_run_is_protected(short_scene):
    scene, path, full = short_scene
    with pytest.raises(RunDirError, match="already holds results"):
        bedload.run(scene, out=full.dir)
    with pytest.raises(RunDirError, match="finished run; nothing to resume"):
        bedload.run(scene, out=full.dir, resume=True)
    other = scene.replace(**{"run.seed": 2})
    with pytest.raises(RunDirError, match="another scene"):
        bedload.run(other, out=full.dir, resume=True)


def test_stale_lock_of_a_dead_process_is_taken_over(tmp_path):
    scene = shipped("collision_pair")
    out = tmp_path / "r"
    out.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / ".lock").write_text(str(dead.pid))
    assert bedload.run(scene, out=out).meta["status"] == "finished"
    # a live process holds it: the OS lock (flock), not the pid in the file, decides
    code = ("import sys, time; from pathlib import Path; from bedload.results import "
            "take_lock; take_lock(Path(sys.argv[1])); print('held', flush=True); time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RunDirError, match="in use by another run"):
            bedload.run(scene, out=out, overwrite=True)
    finally:
        holder.kill()
        holder.wait()


def test_unwritable_directory(tmp_path):
    if os.geteuid() == 0:
        target = "/proc/bedload-run"  # root may write anywhere on a normal file system
    else:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        target = str(locked / "r")
    scene = shipped("collision_pair")
    with pytest.raises(RunDirError, match="cannot create run directory|not writable"):
        bedload.run(scene, out=target)


@pytest.fixture
def small_disk(tmp_path):
    """A 2 MB tmpfs (root only); elsewhere the test cannot fill a disk safely."""
    mount = tmp_path / "disk"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mount)],
                          capture_output=True)
    if done.returncode != 0:
        pytest.skip("mounting a tmpfs needs root")
    yield mount
    subprocess.run(["umount", str(mount)])


def test_disk_full_is_a_clear_error_and_keeps_whole_chunks(small_disk):
    scene = shipped("paper_tau1.50").replace(**{
        "time.packing": 0.02, "time.duration": 0.5, "time.dt": 2e-6,
        "output.every": 2e-6})  # a frame every step: the disk fills within the run
    out = small_disk / "r"
    with pytest.raises(RunDirError, match="No space left on device.*intact"):
        bedload.run(scene, out=out)
    partial = bedload.open_result(out)  # what was written reads back whole
    assert len(partial.frames) > 0 and len(partial.frames) % scene.n_particles == 0
    assert not list(out.rglob(".*tmp*")), "a temporary file was left behind"
    assert not (out / ".lock").exists()
