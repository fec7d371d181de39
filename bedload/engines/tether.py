"""Keep an engine no longer than the bedload process that started it:
`python3 -I tether.py PROGRAM ARGS...` runs PROGRAM as its child, in a process group of
the child's own, and ends that group (PROGRAM's children included: mpirun's ranks, YADE's
threads) once its own parent (bedload) is gone or asks it to (SIGTERM: a time-out, a
stopped cross-check). Without it, an engine started in a session of its own would run on
after a bedload killed with SIGKILL (or stopped by SIGTERM before it could end the
engine), holding its CPU and writing into a run directory nobody watches.

Linux delivers the parent's death as a signal (prctl PR_SET_PDEATHSIG); a parent that
died before that was set is seen by its pid. The tether kills the engine's group and
then reaps the engine itself, so that no zombie is left for an init that may not reap
it. The exit status is PROGRAM's (128 + N where a signal N ended it). It imports only
the standard library and nothing of bedload.
"""

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1
_child = {"pid": 0}  # the engine, once it has its own process group


def _end_engine(signum=None, frame=None):
    """Kill the engine's process group, reap the engine, and exit."""
    pid = _child["pid"]
    if pid:
        try:
            os.killpg(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        try:
            os.waitpid(pid, 0)
        except ChildProcessError:
            pass
    os._exit(128 + signal.SIGKILL)


def main(argv):
    parent = os.getppid()
    signal.signal(signal.SIGTERM, _end_engine)
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        print(f"bedload-tether: prctl: {os.strerror(ctypes.get_errno())}", file=sys.stderr)
        return 126
    if os.getppid() != parent:
        return 128 + signal.SIGKILL  # bedload is gone already: start nothing
    # SIGTERM held back until the engine has its group and _child names it
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    child = os.fork()
    if child == 0:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        os.setpgid(0, 0)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
        try:
            os.execv(argv[0], argv)
        except OSError as exc:
            print(f"bedload-tether: {argv[0]}: {exc.strerror}", file=sys.stderr)
            os._exit(127)
    try:
        os.setpgid(child, child)  # as the child does: whichever runs first
    except (PermissionError, ProcessLookupError):
        pass  # the child has exec'd (its group is set) or already ended
    _child["pid"] = child
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
    _, status = os.waitpid(child, 0)
    _child["pid"] = 0
    code = os.waitstatus_to_exitcode(status)
    return 128 - code if code < 0 else code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
