"""A hostile or careless run directory: planted links, a contested or empty lock, an
--overwrite over an analysed run, a folder of the user's own files. Each test's
docstring says how the old code failed it."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
import time

import pytest

import bedload
from bedload.errors import RunDirError
from bedload.results import ResultWriter
from support.scenes import shipped
from safety.hostile import bedload as cli, one_line_error


@pytest.fixture(scope="module")
def collision(tmp_path_factory):
    return bedload.run(shipped("collision_pair"), out=tmp_path_factory.mktemp("c") / "run")


def test_a_planted_link_at_a_temporary_name_is_not_followed(tmp_path):
    """Temporary files had a predictable name (.NAME.tmpPID): a link planted under it
    made the run write through it, over a file outside the run directory."""
    victim = tmp_path / "victim.txt"
    victim.write_text("the user's file\n")
    out = tmp_path / "run"
    out.mkdir()
    (out / "meta.json").write_text("{}")  # an earlier run's folder
    for name in ("scene.toml", "meta.json", "checkpoint.npz"):
        (out / f".{name}.tmp{os.getpid()}").symlink_to(victim)
    bedload.run(shipped("collision_pair"), out=out, overwrite=True)
    assert victim.read_text() == "the user's file\n"
    assert bedload.open_result(out).meta["status"] == "finished"


def test_overwrite_does_not_delete_through_a_linked_folder(tmp_path, collision):
    """`--overwrite` on a run whose `frames` was a link deleted the .npz files in the
    folder it pointed to."""
    import shutil
    out = tmp_path / "run"
    shutil.copytree(collision.dir, out)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "000000.npz").write_bytes(b"the user's data")
    shutil.rmtree(out / "frames")
    (out / "frames").symlink_to(elsewhere)
    bedload.run(shipped("collision_pair"), out=out, overwrite=True)
    assert (elsewhere / "000000.npz").read_bytes() == b"the user's data"
    assert not (out / "frames").is_symlink() and (out / "frames" / "000000.npz").is_file()


def test_reading_refuses_a_linked_stream_folder(tmp_path, collision):
    """A `frames` folder that is a link to another run's was read through: `export` wrote
    the other run's frames under this run's name and exited 0."""
    import shutil
    out = tmp_path / "run"
    shutil.copytree(collision.dir, out)
    shutil.move(out / "frames", tmp_path / "other")
    (out / "frames").symlink_to(tmp_path / "other")
    line = one_line_error(cli("export", out, "--format", "lammps"))
    assert "frames is a symbolic link" in line


def test_an_empty_lock_left_by_a_full_disk_is_taken_over(tmp_path):
    """A `.lock` whose pid write failed (full disk) blocked the directory for good:
    "in use by another run (process ?)"."""
    out = tmp_path / "run"
    out.mkdir()
    (out / ".lock").write_bytes(b"")
    assert bedload.run(shipped("collision_pair"), out=out).meta["status"] == "finished"
    assert not (out / ".lock").exists()


def test_a_lock_held_by_a_live_process_is_honoured_and_dropped_when_it_dies(tmp_path):
    """The OS lock, not the pid in the file, decides: held, the directory is refused;
    its holder killed (no chance to clean up), the directory is free. The old code had
    no OS lock to hold (a pid file only, which any process could remove)."""
    out = tmp_path / "run"
    code = ("import sys, time; from pathlib import Path; from bedload.results import "
            "take_lock; take_lock(Path(sys.argv[1])); print('held', flush=True); "
            "time.sleep(60)")
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RunDirError, match=f"in use by another run \\(process {holder.pid}"):
            ResultWriter(out, shipped("collision_pair"), {})
    finally:
        holder.kill()
        holder.wait()
    ResultWriter(out, shipped("collision_pair"), {}).close("finished")


def _contend(out, start, results):
    start.wait()
    try:
        w = ResultWriter(out, shipped("collision_pair"), {})
    except RunDirError:
        results.put(0)
        return
    results.put(1)
    time.sleep(0.3)  # hold it while the others try
    w.close("finished")


def test_two_processes_never_both_take_a_stale_lock(tmp_path):
    """A stale pid-file lock was taken over by two processes at once (6 of 200 trials):
    each saw it stale, removed it and created its own. Four processes race for a stale
    lock, twenty times; exactly one wins each time. The old code fails this only as
    often as the race is lost (about one trial in thirty); the empty lock above fails
    it every time."""
    ctx = multiprocessing.get_context("fork")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    for trial in range(20):
        out = tmp_path / f"run{trial}"
        out.mkdir()
        (out / ".lock").write_text(str(dead.pid))  # a killed run's lock
        start, results = ctx.Barrier(4), ctx.Queue()
        racers = [ctx.Process(target=_contend, args=(out, start, results)) for _ in range(4)]
        for r in racers:
            r.start()
        for r in racers:
            r.join(30)
        assert sum(results.get(timeout=5) for _ in racers) == 1, f"trial {trial}"


def test_overwrite_removes_the_old_analysis_and_exports(tmp_path, collision):
    """`--overwrite` over an analysed run left the old `analysis/`: the report then showed
    the old window and q* beside the new run's scene, and judged a claim with them."""
    import shutil
    out = tmp_path / "run"
    shutil.copytree(collision.dir, out)
    (out / "analysis").mkdir()
    (out / "analysis" / "transport.json").write_text(json.dumps({"q_star": 0.123}))
    (out / "vtk").mkdir()
    (out / "vtk" / "frame_000000.vtk").write_text("old")
    (out / "frames.lammpstrj").write_text("old")
    done = cli("run", "collision_pair", "--out", out, "--overwrite")
    assert done.returncode == 0, done.stderr
    assert not (out / "analysis").exists() and not (out / "vtk").exists()
    assert not (out / "frames.lammpstrj").exists()


def test_a_folder_of_the_users_own_files_is_refused(tmp_path):
    """`--out myexp` over a folder holding the user's own `scene.toml` overwrote it
    without asking."""
    mine = tmp_path / "myexp"
    mine.mkdir()
    (mine / "scene.toml").write_text("# my own scene, by hand\n")
    line = one_line_error(cli("run", "collision_pair", "--out", mine))
    assert "not empty and not a run directory" in line and "'scene.toml'" in line
    assert (mine / "scene.toml").read_text() == "# my own scene, by hand\n"
    line = one_line_error(cli("run", "collision_pair", "--out", mine, "--overwrite"))
    assert "not a run directory" in line


def test_a_link_planted_under_an_engine_input_is_not_written_through(tmp_path):
    """The engines' inputs (script, deck, flow table) were written with write_text, which
    follows a link planted under their name: the user's file it pointed to was
    overwritten with the generated script."""
    victim = tmp_path / "victim.txt"
    victim.write_text("the user's file\n")
    deck = tmp_path / "deck"
    deck.mkdir()
    for name in ("yade_script.py", "flow_table.txt"):
        (deck / name).symlink_to(victim)
    done = cli("generate", "paper_tau0.50", "--engine", "yade", "--out", deck)
    assert done.returncode == 0, done.stderr
    assert victim.read_text() == "the user's file\n"
    assert not (deck / "yade_script.py").is_symlink()
