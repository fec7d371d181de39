"""bedload-liggghts: LIGGGHTS with the fluid-forcing fix `bedload/fluid` compiled in.

The source (templates/liggghts/bedload_liggghts.cpp, shipped with the package and copied
beside every generated deck) is LIGGGHTS' main plus the fix; it is compiled against
Debian's libliggghts-dev with mpicxx (libopenmpi-dev) into a cache folder, once per
version of the source: $BEDLOAD_CACHE, else $XDG_CACHE_HOME/bedload, else
~/.cache/bedload. `python -m bedload.engines.fluidfix` builds it and prints its path
(`make test` does so before the tests).
"""

from __future__ import annotations

import hashlib
import importlib.resources
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ..errors import EngineError

SOURCE = "bedload_liggghts.cpp"
NAME = "bedload-liggghts"
HEADERS = Path("/usr/include/liggghts")  # where libliggghts-dev puts LIGGGHTS' headers
COMPILER = "mpicxx"
# no fused multiply-adds: the fix's arithmetic rounds as the native model's
FLAGS = ("-O2", "-ffp-contract=off", f"-I{HEADERS}")
LIBS = ("-lliggghts",)


def source_text() -> str:
    return (importlib.resources.files("bedload") / "templates" / "liggghts" / SOURCE).read_text()


def build_command(source: str | Path, output: str | Path) -> list[str]:
    return [COMPILER, *FLAGS, str(source), *LIBS, "-o", str(output)]


def cache_dir() -> Path:
    root = os.environ.get("BEDLOAD_CACHE")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "bedload"


def launcher(build: bool = True) -> Path:
    """The built launcher (compiled on first use unless `build` is false); an EngineError
    naming the Debian package where a part of the toolchain is missing or the build
    fails, or (build false) where it has not been built."""
    text = source_text()
    key = hashlib.sha256("\0".join([text, *FLAGS, *LIBS]).encode()).hexdigest()[:16]
    path = cache_dir() / f"{NAME}-{key}"
    if path.is_file() and os.access(path, os.X_OK):
        return path
    if not build:
        raise EngineError(f"{NAME} is not built ({path}); build it with "
                          f"'python -m bedload.engines.fluidfix' (make test does)")
    if not (HEADERS / "lammps.h").is_file():
        raise EngineError(f"the LIGGGHTS headers are missing ({HEADERS}); install the Debian "
                          f"package 'libliggghts-dev' (apt-get install libliggghts-dev), or "
                          f"run the plain deck with route='deck'")
    compiler = shutil.which(COMPILER)
    if compiler is None:
        raise EngineError(f"{COMPILER} not found; install the Debian package 'libopenmpi-dev' "
                          f"(apt-get install libopenmpi-dev)")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise EngineError(f"cannot create the build folder {path.parent}: {exc.strerror}") from None
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        src = Path(tmp) / SOURCE
        src.write_text(text)
        built = Path(tmp) / NAME
        done = subprocess.run(build_command(src, built), capture_output=True, text=True)
        if done.returncode != 0:
            tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-15:])
            raise EngineError(f"building {NAME} failed ({' '.join(build_command(SOURCE, NAME))})"
                              f"; is libopenmpi-dev installed?\n{tail}")
        os.replace(built, path)  # atomic: a concurrent build finds a whole file or none
    return path


if __name__ == "__main__":
    try:
        print(launcher())
    except EngineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(4)
