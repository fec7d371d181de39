"""Where a campaign or a report was made: the machine and the source it ran."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

import numba
import numpy as np

from .._version import __version__


def machine() -> dict:
    """CPU, cores, memory, operating system and the versions that set the speed."""
    return dict(cpu=_cpu(), cores=os.cpu_count(), memory_gb=_memory_gb(),
                system=platform.platform(), python=platform.python_version(),
                numpy=np.__version__, numba=numba.__version__)


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gb():
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 1024**2, 1)
    except OSError:
        pass
    return None


def source() -> dict:
    """The commit of the checkout the package runs from (`git rev-parse HEAD`, with
    `dirty` where tracked files differ from it); an installed wheel has no checkout (a
    folder where git tracks no bedload/_version.py), and then the version alone says what ran."""
    here = Path(__file__).resolve().parent.parent  # the package: bedload/
    record = dict(version=__version__, commit=None, dirty=None)

    def git(*args):
        return subprocess.run(["git", *args], cwd=here, capture_output=True, text=True,
                              timeout=10)

    try:
        tracked = git("ls-files", "--error-unmatch", "_version.py").returncode == 0
        commit = git("rev-parse", "HEAD")
        if tracked and commit.returncode == 0:
            status = git("status", "--porcelain", "--untracked-files=no")
            record.update(commit=commit.stdout.strip(), dirty=bool(status.stdout.strip()))
    except (OSError, subprocess.SubprocessError):
        pass
    return record
