"""Engine failures are one clear bedload.errors.EngineError that names the cause (and the
Debian package), with the log's tail: a missing engine, a crash, a time-out, output that
cannot be read. Fake engines stand in for the real ones, so these run everywhere."""

from __future__ import annotations

import json
import os
import stat
import time

import pytest

import bedload
from bedload.engines import liggghts, yade
from bedload.errors import BedloadError, EngineError
from support.engines import need
from support.scenes import D, explicit_scene

ENGINE_ENV = {"yade": "BEDLOAD_YADE_PYTHON", "liggghts": "BEDLOAD_LIGGGHTS"}


def scene():
    return explicit_scene([dict(x=0.01, y=0.01, vx=0.1), dict(x=0.01 + D + 1e-5, y=0.01)])


def fake(tmp_path, body: str):
    """An executable shell script standing in for the engine."""
    path = tmp_path / "fake-engine"
    path.write_text("#!/bin/sh\n" + body + "\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


@pytest.fixture(params=["yade", "liggghts"])
def engine(request, monkeypatch):
    if request.param == "yade":  # the fake needs no yade library on this machine
        monkeypatch.setattr(yade, "library_dirs", lambda: ["/fake/yade/py"])
    return request.param


def run(engine, tmp_path, **kw):
    """A run of the stock engine (for LIGGGHTS the plain deck: BEDLOAD_LIGGGHTS names it)."""
    if engine == "liggghts":
        kw.setdefault("route", "deck")
    return bedload.run(scene(), engine=engine, out=tmp_path / "run", **kw)


def status(tmp_path):
    return json.loads((tmp_path / "run" / "meta.json").read_text())


def test_missing_liggghts_names_the_package(tmp_path, monkeypatch):
    monkeypatch.delenv("BEDLOAD_LIGGGHTS", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # no liggghts on the PATH
    with pytest.raises(EngineError, match=r"LIGGGHTS not found.*apt-get install liggghts"):
        run("liggghts", tmp_path)
    assert not (tmp_path / "run").exists()  # nothing half-made


def test_missing_yade_library_names_the_package(tmp_path, monkeypatch):
    monkeypatch.setattr(yade, "LIBRARY_GLOB", str(tmp_path / "no-yade" / "py"))
    with pytest.raises(EngineError, match=r"YADE is not installed.*apt-get install yade"):
        run("yade", tmp_path)


def test_missing_python_for_yade(tmp_path, monkeypatch):
    monkeypatch.setenv("BEDLOAD_YADE_PYTHON", str(tmp_path / "python3"))
    with pytest.raises(EngineError, match="python3"):
        run("yade", tmp_path)


def test_crash_is_reported_with_the_log_tail(engine, tmp_path, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV[engine],
                       fake(tmp_path, "echo 'ERROR: Lost atoms: original 2 current 1'; exit 1"))
    with pytest.raises(EngineError) as info:
        run(engine, tmp_path)
    message = str(info.value)
    assert "exit code 1" in message and "Lost atoms" in message
    assert isinstance(info.value, BedloadError) and info.value.exit_code != 0
    meta = status(tmp_path)
    assert meta["status"] == "failed" and "exit code 1" in meta["error"]


def test_time_out_ends_the_engine(engine, tmp_path, monkeypatch):
    pid_file = tmp_path / "engine.pid"
    monkeypatch.setenv(ENGINE_ENV[engine],
                       fake(tmp_path, f"echo started; echo $$ > {pid_file}; exec sleep 60"))
    start = time.monotonic()
    with pytest.raises(EngineError, match=r"timed out after 1 s(.|\n)*started"):
        run(engine, tmp_path, timeout=1.0)
    assert time.monotonic() - start < 10
    assert status(tmp_path)["status"] == "failed"
    assert not os.path.exists(f"/proc/{pid_file.read_text().strip()}")  # killed and reaped


VERSION_LINE = {"yade": "echo 'bedload-engine-version: yade 2023.02a threads 1'",
                "liggghts": "echo 'LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, fake)'"}


def test_unreadable_output(engine, tmp_path, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV[engine], fake(
        tmp_path, VERSION_LINE[engine] + "; echo garbage > frames.dump; exit 0"))
    with pytest.raises(EngineError, match="unreadable"):
        run(engine, tmp_path)


def test_no_output(engine, tmp_path, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV[engine], fake(tmp_path, VERSION_LINE[engine] + "; exit 0"))
    with pytest.raises(EngineError, match="cannot be read"):
        run(engine, tmp_path)


def test_output_with_missing_frames(engine, tmp_path, monkeypatch):
    one_frame = ("printf 'ITEM: TIMESTEP\\n0\\nITEM: NUMBER OF ATOMS\\n1\\nITEM: BOX BOUNDS pp ff ff"
                 "\\n0 1\\n0 1\\n0 1\\nITEM: ATOMS id type x ix y vx vy omegaz ncontact touched"
                 "\\n1 1 0.01 0 0.01 0 0 0 0 0\\n' > frames.dump")
    monkeypatch.setenv(ENGINE_ENV[engine], fake(tmp_path, VERSION_LINE[engine] + "; "
                                                + one_frame))
    with pytest.raises(EngineError, match="1 of 2 particles"):
        run(engine, tmp_path)


def test_bad_parallel_count(tmp_path):
    with pytest.raises(EngineError, match="at least 1"):
        run("liggghts", tmp_path, mpi=0)


def test_unknown_option_is_refused(tmp_path):
    with pytest.raises(BedloadError, match="no option"):
        run("yade", tmp_path, mpi=2)


def test_engine_gets_no_stdin(engine, tmp_path, monkeypatch):
    """An engine that waits for input (the yade launcher's prompt would) ends at once."""
    monkeypatch.setenv(ENGINE_ENV[engine], fake(tmp_path, "read line || exit 3"))
    with pytest.raises(EngineError, match="exit code 3"):
        run(engine, tmp_path, timeout=20.0)


@pytest.mark.engine
@pytest.mark.parametrize("name, options, bad_line", [
    ("liggghts", {"route": "deck"}, "bogus_command 1 2 3"),
    ("liggghts", {"route": "fix"}, "bogus_command 1 2 3"),
    ("yade", {}, "O.bogus_attribute()"),
])
def test_real_engine_rejecting_its_input(name, options, bad_line, tmp_path, monkeypatch):
    """An input the real engine rejects: one EngineError with the engine's own complaint
    from the log, and the run directory (input and log) kept."""
    need(name)
    module = {"yade": yade, "liggghts": liggghts}[name]
    render = module.render_inputs

    def broken(plan, out_dir):
        paths = render(plan, out_dir)
        for main in paths:
            if main.name in (yade.SCRIPT, liggghts.DECK, liggghts.FIX_DECK):
                main.write_text(main.read_text() + "\n" + bad_line + "\n")
        return paths

    monkeypatch.setattr(module, "render_inputs", broken)
    with pytest.raises(EngineError) as info:
        bedload.run(scene(), engine=name, out=tmp_path / "run", **options)
    message = str(info.value)
    assert ("bogus_command" in message) or ("bogus_attribute" in message), message
    kept = {p.name for p in (tmp_path / "run").iterdir()}
    assert status(tmp_path)["status"] == "failed" and len(kept) > 2


def test_fix_route_names_what_its_build_needs(tmp_path, monkeypatch):
    """The fix route's launcher is built on first use: a missing header package, compiler
    or a failing build is one EngineError naming the Debian package, before any run."""
    from bedload.engines import fluidfix
    monkeypatch.setenv("BEDLOAD_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(fluidfix, "HEADERS", tmp_path / "no-headers")
    with pytest.raises(EngineError, match="apt-get install libliggghts-dev"):
        run("liggghts", tmp_path, route="fix")
    assert not (tmp_path / "run").exists()
    (tmp_path / "headers").mkdir()
    (tmp_path / "headers" / "lammps.h").write_text("")
    monkeypatch.setattr(fluidfix, "HEADERS", tmp_path / "headers")
    monkeypatch.setattr(fluidfix, "COMPILER", "no-such-mpicxx")
    with pytest.raises(EngineError, match="apt-get install libopenmpi-dev"):
        run("liggghts", tmp_path, route="fix")
    monkeypatch.setattr(fluidfix, "COMPILER", fake(tmp_path, "echo 'fatal: no luck' >&2; exit 1"))
    with pytest.raises(EngineError, match="(?s)building bedload-liggghts failed.*no luck"):
        run("liggghts", tmp_path, route="fix")


def test_unknown_route_is_refused(tmp_path):
    with pytest.raises(EngineError, match="route 'tube' is unknown"):
        run("liggghts", tmp_path, route="tube")
    assert not (tmp_path / "run").exists()
