"""An engine as a subprocess: finding its executable, its environment and network (MPI
on loopback, a network namespace of its own where the system allows one), its time
limit, and the run with its log."""

from __future__ import annotations

import functools
import os
import shutil
import signal
import subprocess
import sys
import threading
import time as wallclock
from pathlib import Path

from ..errors import EngineError
from .plan import Plan

LOG_TAIL = 20  # lines of the engine's log quoted in an error
# default time limit: a start-up allowance plus, per step, a fixed cost (LIGGGHTS parses
# its atom-style formulas every step, YADE runs Python every step) and a cost per
# particle, each about ten times the slowest measured (docs/engines.md)
TIMEOUT_BASE = 120.0  # s
TIMEOUT_PER_STEP = 3e-3  # s
TIMEOUT_PER_UPDATE = 2e-5  # s per particle-step


def require(path_or_name: str, package: str, what: str) -> str:
    """The full path of an executable, or an EngineError naming the Debian package."""
    found = shutil.which(path_or_name)
    if found is None:
        raise EngineError(f"{what} not found ('{path_or_name}'); install the Debian package "
                          f"'{package}' (apt-get install {package})")
    return found


def log_tail(path: Path, lines: int = LOG_TAIL) -> str:
    try:
        text = path.read_text(errors="replace").rstrip().splitlines()
    except OSError:
        return "(no log)"
    return "\n".join(text[-lines:]) or "(empty log)"


# OpenMPI, which LIGGGHTS links, would open TCP listeners on every interface: the byte
# transfer layer between ranks, the daemon's out-of-band channel and PMIx's tool port. A
# run is on one machine, so ranks talk through shared memory and PMIx on loopback. The
# out-of-band channel of OpenMPI 4 binds every interface whatever its settings say (a
# socket scan of a run showed it): hence the run's own network namespace (isolated).
MPI_ENVIRONMENT = {
    "OMPI_MCA_btl": "self,vader",
    "OMPI_MCA_btl_tcp_if_include": "lo",
    "OMPI_MCA_oob_tcp_if_include": "lo",
    "PMIX_MCA_ptl_tcp_if_include": "lo",
    "PMIX_MCA_ptl_tcp_remote_connections": "0",
}


ISOLATE = Path(__file__).with_name("isolate.py")


@functools.lru_cache(maxsize=1)
def network_namespace() -> str | None:
    """None where an engine can be started in a network namespace of its own
    (bedload/engines/isolate.py); else why not. Asked once per process."""
    try:
        done = subprocess.run([sys.executable, "-I", str(ISOLATE), shutil.which("true")
                               or "/bin/true"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return str(exc)
    return None if done.returncode == 0 else (done.stderr.strip() or f"exit {done.returncode}")


def isolated(argv: list) -> tuple[list, str]:
    """argv started in its own network namespace where the system allows one, and what
    the run's network is (meta.json's `network`)."""
    why = network_namespace()
    if why is None:
        return [sys.executable, "-I", str(ISOLATE)] + list(argv), "none (loopback only)"
    return list(argv), f"shared with the machine ({why}); MPI kept on loopback"


def engine_environment(**extra) -> dict:
    """The environment of an engine's process: this one's, with MPI kept on the machine
    and the engine's own settings (extra)."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("OMPI_MCA_btl", "OMPI_MCA_oob", "PMIX_MCA_ptl"))}
    env.update(MPI_ENVIRONMENT)
    env.update(extra)
    return env


def default_timeout(p: Plan) -> float:
    return TIMEOUT_BASE + (TIMEOUT_PER_STEP + TIMEOUT_PER_UPDATE * len(p.bodies)) * \
        p.schedule.n_total


TETHER = Path(__file__).with_name("tether.py")
END_WAIT = 10.0  # s a tether has to end its engine before it is killed itself
_RUNNING: set = set()  # the engines' processes this process has running, in any thread
_RUNNING_LOCK = threading.Lock()


def execute(argv: list, cwd: Path, log: Path, timeout: float, env: dict, name: str,
            package: str) -> float:
    """Run argv in cwd with stdout and stderr into log; returns the wall time. A
    non-zero exit or the time limit is an EngineError quoting the log's tail. The engine
    gets its own process group so that a time-out ends mpirun's ranks as well, and runs
    tethered (tether.py) so that the group ends with this process however it ends."""
    start = wallclock.perf_counter()
    log.unlink(missing_ok=True)  # a link planted under the log's name goes, not its target
    with open(log, "xb") as out:
        try:
            proc = subprocess.Popen([sys.executable, "-I", str(TETHER), *argv], cwd=cwd,
                                    stdout=out, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, env=env, start_new_session=True)
        except OSError as exc:
            raise EngineError(f"{name} could not start ({argv[0]}: {exc.strerror}); "
                              f"install the Debian package '{package}'") from None
        with _RUNNING_LOCK:
            _RUNNING.add(proc)
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            _end(proc)
            raise EngineError(f"{name} timed out after {timeout:g} s (log {log}):\n"
                              f"{log_tail(log)}") from None
        except BaseException:
            _end(proc)
            raise
        finally:
            with _RUNNING_LOCK:
                _RUNNING.discard(proc)
    if code != 0:
        raise EngineError(f"{name} failed with exit code {code} (log {log}):\n{log_tail(log)}")
    return wallclock.perf_counter() - start


def _end(proc):
    """End an engine run: its tether kills the engine's process group and reaps it; a
    tether that does not answer within END_WAIT is killed with all in its own group."""
    try:
        proc.send_signal(signal.SIGTERM)
    except ProcessLookupError:
        pass  # it ended on its own in the meantime
    try:
        proc.wait(timeout=END_WAIT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def end_engines():
    """Kill every engine this process has running: for a caller that stops while its
    engine runs go on in other threads (an interrupt reaches only the main thread)."""
    with _RUNNING_LOCK:
        running = list(_RUNNING)
    for proc in running:
        _end(proc)
