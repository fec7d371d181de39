"""`bedload analyze` on the command line: the files it writes, one-line errors, and the
run directory left as it was."""

import hashlib
import subprocess
import sys

import numpy as np

from support.cli import bedload, one_line_error
from support.synthetic import D, scene, times, tracks, write_result


def digest(directory):
    return {p.relative_to(directory): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def test_analyze_writes_its_files_and_leaves_the_run_alone(tmp_path):
    t = times(0.3)
    sc = scene()
    x = 0.25 * sc.width + 0.25 * t[None, :]  # two domain widths in the window: exact
    run = write_result(tmp_path / "run", sc, t, tracks(1, t.size, x_unwrapped=x, y=2 * D,
                                                       vx=0.25)).dir
    before = digest(run)
    proc = bedload("analyze", str(run), "--out", str(tmp_path / "a"), "--from", "0.1")
    assert proc.returncode == 0, proc.stderr
    assert "t = 0.1 .. 0.3 s" in proc.stdout and "q* = " in proc.stdout
    for name in ("profiles.csv", "modes.csv", "segments.csv", "collisions.csv", "claims.csv",
                 "measurements.csv", "transport.json", "analysis.json", "bed.json", "bed.csv",
                 "bed_grains.csv", "figures/fig4_modes.png", "figures/fig11_collisions.svg"):
        assert (tmp_path / "a" / name).is_file(), name
    assert "packed bed (lattice): mean |psi_6| = " in proc.stdout
    assert digest(run) == before
    assert np.isclose(float(proc.stdout.split("q* = ")[1].split()[0]),
                      float(proc.stdout.split("(flux), ")[1].split()[0]), rtol=1e-3)


def test_errors_are_one_line(tmp_path):
    assert "not a run directory" in one_line_error(bedload("analyze", str(tmp_path)), code=None)
    t = times(0.05)
    run = write_result(tmp_path / "run", scene(), t, tracks(1, t.size, y=2 * D)).dir
    line = one_line_error(bedload("analyze", str(run), "--from", "1.0", "--no-figures"), code=None)
    assert "choose --from below 0.05" in line


# rcParams.copy() reads the settings as they are (the backend too) without resolving
# them, which would import pyplot
IMPORTS = """
import importlib, sys
import matplotlib
settings = matplotlib.rcParams.copy()
for module in ("bedload.analysis.figures", "bedload.report.figures",
               "bedload.crosscheck.figures"):
    importlib.import_module(module)
print(matplotlib.rcParams.copy() == settings, "matplotlib.pyplot" in sys.modules)
"""


def test_figure_modules_leave_matplotlib_as_they_found_it():
    """They draw on figures pyplot does not hold: no backend chosen, no setting changed,
    so a user's own pyplot session goes on as it was."""
    proc = subprocess.run([sys.executable, "-c", IMPORTS], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "False"]
