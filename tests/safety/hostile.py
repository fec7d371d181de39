"""What the hostile-input tests share: the command line and its one-line-error check
(support.cli, taken in here for them), bedload started as from a terminal, and the ways
to take a disk away (full, read-only) from one command."""

from __future__ import annotations

import resource
import shutil
import signal
import subprocess
import sys

import pytest

from support.cli import bedload, one_line_error  # noqa: F401  (the safety tests' own)


def started(*args) -> subprocess.Popen:
    """`bedload ARGS` started as from a terminal: in a process group of its own (signal it
    with os.killpg, as Ctrl-C does), stderr piped, and SIGINT at its default action. A
    shell that starts pytest in the background (`pytest &` without job control) makes it
    ignore SIGINT, and an ignored signal stays ignored in every child: Python would then
    install no KeyboardInterrupt and a Ctrl-C test could never pass."""
    return subprocess.Popen([sys.executable, "-m", "bedload.cli", *map(str, args)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def full_disk(limit: int = 0):
    """preexec_fn: the child may write no more than `limit` bytes to a file; beyond, a
    write fails as on a full disk (EFBIG: Python ignores SIGXFSZ). No privilege needed."""
    def cap():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return cap


def read_only(folder) -> tuple:
    """The prefix that runs a command with `folder` mounted read-only for it alone (a
    private mount namespace; util-linux unshare); skips where the system allows none."""
    unshare = shutil.which("unshare")
    if unshare is None:
        pytest.skip("unshare (util-linux) is not installed")
    script = 'mount --bind "$0" "$0" && mount -o remount,ro,bind "$0" "$0" && exec "$@"'
    prefix = (unshare, "-rm", "sh", "-c", script, str(folder))
    probe = subprocess.run([*prefix, "sh", "-c", f'! touch "{folder}/.probe" 2>/dev/null'],
                           capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"no private read-only mount here: {probe.stderr.decode()[:200]}")
    return prefix


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def wait_gone(pids, limit: float) -> set:
    """The pids still alive after up to `limit` seconds."""
    import time
    deadline = time.monotonic() + limit
    left = set(pids)
    while left and time.monotonic() < deadline:
        left = {p for p in left if alive(p)}
        time.sleep(0.1)
    return {p for p in left if alive(p)}


def no_escape(text: str) -> bool:
    return "\x1b" not in text and all(c == "\n" or c.isprintable() for c in text)


