"""A sweep's local workers live only as long as the sweep: killed without warning
(SIGKILL), the sweep takes its workers with it and frees their runs' locks; Ctrl-C ends
it with the documented exit code 130."""

from __future__ import annotations

import os
import signal
import time

from safety.hostile import started, wait_gone
from safety.sockets import cmdline, descendants

ARGS = ["--cases", "paper_tau0.50", "--jobs", "2", "--packing", "0.02", "--duration", "3"]


def _start(out, seeds=2):
    return started("sweep", *ARGS, "--seeds", seeds, "--out", out)


def _runs(out):
    return [out / "runs" / "native" / "paper_tau0.50" / f"seed{k}" for k in (1, 2)]


def _wait_running(proc, out, limit=120.0):
    """Until both workers write their runs' checkpoints (both are in the kernel)."""
    deadline = time.monotonic() + limit
    while not all((r / "checkpoint.npz").is_file() for r in _runs(out)):
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, "the workers did not start their runs"
        time.sleep(0.05)


def test_a_killed_sweep_takes_its_workers_with_it(tmp_path):
    """After SIGKILL of the sweep's main process both workers kept running, holding the
    run locks: a rerun failed, and the workers were alive 70 s later."""
    out = tmp_path / "sweep"
    proc = _start(out)
    try:
        _wait_running(proc, out)
        workers = descendants(proc.pid)
        assert len(workers) >= 2
        proc.kill()  # the main process only: its workers get no signal from anyone
        proc.wait()
        left = wait_gone(workers, limit=20.0)
        assert not left, f"workers {sorted(left)} outlived their sweep"
        from bedload.results import take_lock
        for run in _runs(out):  # their locks are free: a new run may take them
            os.close(take_lock(run))
    finally:
        for pid in descendants(proc.pid) | {proc.pid}:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def test_ctrl_c_of_a_sweep_exits_130(tmp_path):
    """Ctrl-C (SIGINT to the terminal's process group) ended a sweep with exit code 2,
    against the documented 130; the workers checkpoint their runs and exit too. With
    more runs than workers, the workers went on to the runs the pool had queued for
    them (seeds 3 and 4 ran to their end after the Ctrl-C): none starts now."""
    out = tmp_path / "sweep"
    proc = _start(out, seeds=4)
    try:
        _wait_running(proc, out)
        workers = descendants(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        assert "Traceback" not in err and "run the same command again" in err, err
        assert not wait_gone(workers, limit=20.0)
        queued = out / "runs" / "native" / "paper_tau0.50"
        assert not (queued / "seed3").exists() and not (queued / "seed4").exists()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def test_a_worker_killed_from_outside_ends_the_sweep_in_one_line(tmp_path):
    """A worker killed by someone else (SIGKILL of its pid) broke the pool: the sweep
    ended with concurrent.futures' traceback. It says so in one line now, and stops."""
    out = tmp_path / "sweep"
    proc = _start(out)
    try:
        _wait_running(proc, out)
        workers = [p for p in descendants(proc.pid) if "spawn_main" in cmdline(p)]
        assert len(workers) == 2
        os.kill(workers[0], signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode not in (0, 130), err
        assert "Traceback" not in err and "killed from outside" in err, err
        assert len(err.strip().splitlines()) == 1, err
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
