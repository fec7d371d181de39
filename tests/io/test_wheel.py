"""The package stands on its own: a wheel built from the checkout, installed into a
fresh virtual environment in a temporary directory, runs `bedload check` on a shipped
scene and `bedload demo` from another directory: scenes, templates and reference data
travel inside it (bedload.data)."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run(argv, cwd, env=None):
    proc = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{argv}:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    return proc


def test_wheel_installs_and_runs_from_elsewhere(tmp_path):
    wheels = tmp_path / "wheels"
    run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(ROOT)],
        cwd=tmp_path)
    (wheel,) = wheels.glob("bedload-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    run([str(python), "-m", "pip", "install", "-q", "--no-deps", str(wheel)], cwd=tmp_path)
    # the dependencies from this environment, after the new one's own site-packages (a
    # path in a .pth file is appended, and .pth files inside it are not read, so this
    # environment's editable bedload stays out)
    site = Path(run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()"
                                        "['purelib'])"], cwd=tmp_path).stdout.strip())
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    where = run([str(python), "-c", "import bedload; print(bedload.__file__)"], elsewhere, env)
    assert where.stdout.strip().startswith(str(env_dir)), where.stdout
    bedload = str(env_dir / "bin" / "bedload")
    check = run([bedload, "check", "paper_tau0.50.toml"], elsewhere, env)
    assert "stable: dt = 1e-06 s" in check.stdout
    run([bedload, "demo", "--out", "demo", "--duration", "0.05"], elsewhere, env)
    assert (elsewhere / "demo" / "run" / "meta.json").is_file()
    assert (elsewhere / "demo" / "summary.json").is_file()
