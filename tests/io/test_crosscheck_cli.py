"""`bedload crosscheck` on the command line: the listing, and one-line errors for what a
user can get wrong (nothing runs, nothing is written)."""

import subprocess
import sys


def crosscheck(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bedload.cli", "crosscheck", *args],
                          capture_output=True, text=True, cwd=cwd)


def test_list_names_every_suite_and_its_scenes():
    proc = crosscheck("--list", "--quick")
    assert proc.returncode == 0
    for line in ("1 impacts:", "2 packing:", "3 contact_forces:", "5 stiffness:",
                 "    batch-mu0.5", "    paper-dt-2e-5"):
        assert line in proc.stdout


def test_unknown_suite_or_code_is_one_line(tmp_path):
    for args, message in ((("nosuch",), "'nosuch' is neither a suite"),
                          (("impacts", "--engines", "native,lammps"), "unknown code 'lammps'")):
        proc = crosscheck(*args, "--out", str(tmp_path / "x"))
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], proc.stderr
        assert not (tmp_path / "x").exists()
