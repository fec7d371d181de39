"""The command line's small edges: numbers it took on trust, a suggestion that named the
key given, an output folder created before a refusal, and a full or read-only disk under
`analyze`, `export` and `sweep`."""

from __future__ import annotations

import shutil

import pytest

import bedload
from bedload.errors import BedloadError
from support.scenes import small_bed
from safety.hostile import bedload as cli, full_disk, one_line_error, read_only


def test_a_negative_timeout_is_refused(tmp_path):
    """`--timeout -1` was accepted: the engine run then "timed out after -1 s"."""
    for value in ("-1", "0", "nan", "inf"):
        line = one_line_error(cli("run", "collision_pair", "--engine", "yade", "--timeout",
                                  value, "--out", tmp_path / "r"))
        assert "--timeout" in line and "> 0" in line
    assert not (tmp_path / "r").exists()
    with pytest.raises(BedloadError, match="timeout"):
        bedload.run(small_bed(), engine="yade", out=tmp_path / "api", timeout=-1.0)


def test_a_section_given_as_a_key_is_named_as_such(tmp_path):
    """`--set time=1` answered "unknown scene key 'time' (did you mean 'time'?)"."""
    line = one_line_error(cli("sweep", "--set", "time=1", "--cases", "collision_pair",
                              "--out", tmp_path / "s"))
    assert "did you mean" not in line and "SECTION.NAME" in line and "time.dt" in line


def test_zero_jobs_is_refused_before_the_folder_is_made(tmp_path):
    """`--jobs 0` created the output folder, then refused."""
    line = one_line_error(cli("sweep", "--jobs", "0", "--out", tmp_path / "s"))
    assert "--jobs 0" in line
    assert not (tmp_path / "s").exists()
    from bedload.sweep import SweepError, sweep
    with pytest.raises(SweepError, match="--jobs 0"):
        sweep(tmp_path / "api", jobs=0, progress=False)
    assert not (tmp_path / "api").exists()


@pytest.fixture(scope="module")
def sheared(tmp_path_factory):
    out = tmp_path_factory.mktemp("sheared") / "run"
    bedload.run(small_bed(**{"output.contacts": False}), out=out)
    return out


def _copy(src, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(src, out)
    return out


@pytest.mark.parametrize("command", ["analyze", "export"])
def test_a_full_disk_under_analyze_and_export_is_one_line(sheared, tmp_path, command):
    """`analyze` and `export` on a full disk gave tracebacks (`run` already refused in one
    line). The disk is full for the command alone: no file may grow past 20 kB, so the
    analysis' tables fit and its figures do not (the old code died in the PNG writer)."""
    out = _copy(sheared, tmp_path)
    args = ["--format", "vtk"] if command == "export" else []
    limit = 20_000 if command == "analyze" else 0
    line = one_line_error(cli(command, out, *args, preexec_fn=full_disk(limit)))
    assert "File too large" in line or "No space" in line, line
    assert not list(out.rglob(".*.tmp")), "a temporary file was left behind"


@pytest.mark.parametrize("command", ["analyze", "export", "sweep"])
def test_a_read_only_disk_under_analyze_export_and_sweep_is_one_line(sheared, tmp_path,
                                                                       command):
    """`analyze`, `export` and `sweep --out` on a read-only disk gave tracebacks."""
    out = _copy(sheared, tmp_path)
    prefix = read_only(tmp_path)
    args = {"analyze": [out, "--no-figures"], "export": [out, "--format", "lammps"],
            "sweep": ["--cases", "paper_tau0.50", "--seeds", "1", "--duration", "0.01",
                      "--packing", "0.01", "--out", tmp_path / "sweep"]}[command]
    line = one_line_error(cli(command, *args, wrap=prefix))
    assert "Read-only file system" in line, line
