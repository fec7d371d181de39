"""CI is strict: with CI=true a skipped test fails (tests/conftest.py). The mutant is the
same skipping test run without CI=true, which passes as a skip."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

CONFTEST = Path(__file__).resolve().parents[1] / "conftest.py"


def _pytest(tmp_path, ci: bool):
    shutil.copy(CONFTEST, tmp_path / "conftest.py")
    (tmp_path / "test_skips.py").write_text(
        "import pytest\n\n\ndef test_skips():\n    pytest.skip('engine missing')\n")
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    if ci:
        env["CI"] = "true"
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(tmp_path)], capture_output=True, text=True, env=env,
                          cwd=tmp_path)


def test_a_skip_fails_under_ci(tmp_path):
    done = _pytest(tmp_path, ci=True)
    assert done.returncode == 1, done.stdout
    assert "1 failed" in done.stdout and "a skip is a failure here (Skipped: engine missing)" in done.stdout


def test_a_skip_is_a_skip_elsewhere(tmp_path):
    done = _pytest(tmp_path, ci=False)
    assert done.returncode == 0, done.stdout
    assert "1 skipped" in done.stdout
