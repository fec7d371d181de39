"""An engine lives only as long as the bedload process that started it: killed without
warning (SIGKILL), a bedload takes its engine's process group with it (the engine runs
tethered, bedload/engines/tether.py); Ctrl-C or SIGTERM of a cross-check ends the engine
runs going on in its other threads and exits 130. Before, the engine ran on, its
children (YADE's threads, mpirun's ranks) too: in a session of its own no signal of the
terminal reached it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from safety.hostile import alive, started, wait_gone
from safety.sockets import cmdline, descendants
from support.engines import need

# a bedload process that starts an "engine" (sleep) as the runner does, and waits for it
RUNNER = """
import sys
from pathlib import Path
from bedload.engines.process import engine_environment, execute
execute(["/bin/sleep", "300"], Path(sys.argv[1]), Path(sys.argv[1]) / "engine.log", 600,
        engine_environment(), "sleep", "coreutils")
"""
# the mutant: the same engine started in a session of its own without the tether
UNTETHERED = """
import subprocess, time
subprocess.Popen(["/bin/sleep", "300"], start_new_session=True)
time.sleep(300)
"""


def _engine_of(parent: subprocess.Popen, limit=30.0) -> set:
    """The pids of the sleep the parent started, once it runs."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        found = {p for p in descendants(parent.pid) if _comm(p) == "sleep"}
        if found:
            return found
        assert parent.poll() is None, parent.stderr.read()
        time.sleep(0.05)
    raise AssertionError("the engine did not start")


def _comm(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/comm") as fh:
            return fh.read().strip()
    except OSError:
        return ""


@pytest.mark.parametrize("tethered", [True, False])
def test_a_killed_bedload_takes_its_engine_with_it(tmp_path, tethered):
    parent = subprocess.Popen([sys.executable, "-c", RUNNER if tethered else UNTETHERED,
                               str(tmp_path)], stderr=subprocess.PIPE, text=True)
    engine = _engine_of(parent)
    try:
        parent.kill()
        parent.wait()
        left = wait_gone(engine, limit=5.0)
        if tethered:
            assert not left, f"the engine {sorted(left)} outlived the bedload that started it"
        else:  # the control: without the tether nothing ends it
            assert left == engine
    finally:
        for pid in engine:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_crosscheck_ends_its_engine_runs(tmp_path, sig):
    """The sheared suite runs YADE in a thread beside the native run: Ctrl-C (SIGINT to
    the group) or SIGTERM ends both, exit code 130 within seconds."""
    need("yade")
    proc = started("crosscheck", "sheared", "--engines", "native,yade", "--quick", "--out",
                   tmp_path / "xc")
    try:
        deadline = time.monotonic() + 120
        while not any("yade_script" in cmdline(p) for p in descendants(proc.pid)):
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, "YADE did not start"
            time.sleep(0.1)
        engines = descendants(proc.pid)
        if sig == signal.SIGINT:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 130, err
        assert "Traceback" not in err, err
        assert not wait_gone(engines, limit=10.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
