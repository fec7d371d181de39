"""The command line run as a user runs it, and the check that an error is one line
without a traceback."""

from __future__ import annotations

import subprocess
import sys


def bedload(*args, cwd=None, timeout=300, preexec_fn=None, wrap=()):
    return subprocess.run([*wrap, sys.executable, "-m", "bedload.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=timeout,
                          preexec_fn=preexec_fn)


def one_line_error(proc, code=2) -> str:
    """The command failed with `code` (None: any non-zero) and said so in one line."""
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert proc.returncode != 0 if code is None else proc.returncode == code, proc.stderr
    return lines[0]
