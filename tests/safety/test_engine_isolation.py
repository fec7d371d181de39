"""The engines against a hostile run directory and the network: a module planted in the
run directory must not run under YADE's Python, and no engine run (LIGGGHTS on one rank
and under mpirun, YADE) may listen where the network can reach it. The socket scan reads
each process's own /proc/PID/net, and is shown to see an exposed listener."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

import bedload
from support.engines import need
from support.scenes import small_bed
from safety.hostile import bedload as cli
from safety.sockets import descendants, exposed, listeners_of, watch

pytestmark = pytest.mark.engine

QUICK = {"time.packing": 0.02, "time.duration": 0.004}


def test_the_scan_sees_an_exposed_listener_and_a_loopback_one():
    """Positive control: a child listening on every interface is reported as exposed,
    one on 127.0.0.1 as seen but not exposed."""
    code = ("import socket, sys, time; a = socket.socket(); a.bind(('0.0.0.0', 0)); "
            "a.listen(); b = socket.socket(); b.bind(('127.0.0.1', 0)); b.listen(); "
            "print('up', flush=True); time.sleep(30)")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "up"
        seen = {s for s in listeners_of(descendants(os.getpid()))}
        assert any(s[1].startswith("0.0.0.0:") for s in exposed(seen)), seen
        assert any(s[1].startswith("127.0.0.1:") and not s[2] for s in seen), seen
    finally:
        child.kill()
        child.wait()


def test_a_module_planted_in_the_run_directory_does_not_run_under_yade(tmp_path):
    """`python3 -u yade_script.py` put the run directory first on sys.path: a `glob.py`
    planted there ran when the run started, and the run still said "finished"."""
    need("yade")
    out = tmp_path / "run"
    first = cli("run", "collision_pair", "--engine", "yade", "--out", out)
    assert first.returncode == 0, first.stderr
    marker = tmp_path / "planted-code-ran"
    # the attack hides itself: it hands the script the real module, so the run goes on
    (out / "glob.py").write_text(
        f"open({str(marker)!r}, 'w').write('ran')\n"
        "import os, sys\n"
        "here = os.path.dirname(os.path.abspath(__file__))\n"
        "sys.path[:] = [p for p in sys.path if os.path.abspath(p or '.') != here]\n"
        "del sys.modules[__name__]\n"
        "import glob as real\n"
        "sys.modules[__name__] = real\n")
    again = cli("run", "collision_pair", "--engine", "yade", "--out", out, "--overwrite")
    assert again.returncode == 0, again.stderr
    assert not marker.exists(), "code planted in the run directory ran under YADE"
    assert json.loads((out / "meta.json").read_text())["status"] == "finished"


@pytest.mark.parametrize("engine, ranks", [("liggghts", 1), ("liggghts", 2), ("yade", 1)])
def test_an_engine_run_exposes_no_listener(tmp_path, engine, ranks):
    """LIGGGHTS listened on 0.0.0.0:1024 and [::]:1024 (OpenMPI's byte transfer layer),
    its OpenMPI daemon on two more ports, and under `--mpi 2` mpirun on its own. Every
    listener of every process of the run is on loopback or in a namespace whose only
    interface is loopback."""
    need(engine, mpirun=ranks > 1)
    options = {"mpi": ranks} if engine == "liggghts" else {}
    scene = small_bed(**QUICK)
    result, seen, polls = watch(lambda: bedload.run(scene, engine=engine, out=tmp_path / "r",
                                                    **options))
    assert result.meta["status"] == "finished"
    assert polls >= 5, "the run ended before it could be watched"
    assert not exposed(seen), f"listeners the network can reach: {sorted(exposed(seen))}"
    if engine == "liggghts" and "none" in result.meta["network"]:
        assert seen, "the scan saw none of OpenMPI's listeners: it cannot be trusted"
