"""Keep an engine no longer than the bedload process that started it:
`python3 -I tether.py PROGRAM ARGS...` runs PROGRAM as its child and, once its own parent
(bedload) is gone, kills its whole process group, PROGRAM's children included (mpirun's
ranks, YADE's threads). Without it, an engine started in a session of its own would run
on after a bedload killed with SIGKILL (or stopped by SIGTERM before it could end the
engine), holding its CPU and writing into a run directory nobody watches.

Linux delivers the parent's death as a signal (prctl PR_SET_PDEATHSIG); a parent that
died before that was set is seen by its pid. The exit status is PROGRAM's (128 + N where a
signal N ended it). It imports only the standard library and nothing of bedload.
"""

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1


def _end_group(signum=None, frame=None):
    os.killpg(0, signal.SIGKILL)  # this process too: nothing is left to report to


def main(argv):
    parent = os.getppid()
    signal.signal(signal.SIGTERM, _end_group)
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        print(f"bedload-tether: prctl: {os.strerror(ctypes.get_errno())}", file=sys.stderr)
        return 126
    if os.getppid() != parent:
        _end_group()
    child = os.fork()
    if child == 0:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        try:
            os.execv(argv[0], argv)
        except OSError as exc:
            print(f"bedload-tether: {argv[0]}: {exc.strerror}", file=sys.stderr)
            os._exit(127)
    _, status = os.waitpid(child, 0)
    code = os.waitstatus_to_exitcode(status)
    return 128 - code if code < 0 else code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
