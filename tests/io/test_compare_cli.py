"""`bedload compare` on native runs of a short sheared bed: two seeds agree, a changed
drag coefficient or a result with doubled velocities differs, different scenes are
refused, and a user's mistakes are one line.

The bed (3 loose layers of 5 at tau* = 1.5, 2 s sheared, averaged over the second
second) reaches its transport rate in about 0.5 s; its q* carries an error of about
2 %. Two seeds are two samples of one law, so their agreement is statistical: this pair
agrees far inside the limits (|z| of q* below 0.1 of 3; every profile's chi2/ndof below
0.9 of its bound 1.8), which two samples miss together about once in 300 per quantity.
"""

import hashlib
import json
import shutil
import subprocess
import sys

import pytest

import bedload
from bedload import Scene
from support.results import doubled_velocities

BED = {"fluid.shields": 1.5, "bed.layers": 3, "time.dt": 2e-6, "time.packing": 0.3,
       "time.duration": 2.0, "output.collisions": True}
SCENES = {"seed1": BED, "seed2": dict(BED, **{"run.seed": 2}),
          "drag": dict(BED, **{"fluid.cd_inf": 0.8})}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """runs(name) -> the run directory of SCENES[name], run once for the module."""
    root = tmp_path_factory.mktemp("compare")
    made = {}

    def get(name):
        if name not in made:
            made[name] = bedload.run(Scene().replace(**SCENES[name]), out=root / name).dir
        return made[name]

    return get


def bedload_cli(*args):
    return subprocess.run([sys.executable, "-m", "bedload.cli", *map(str, args)],
                          capture_output=True, text=True)


def one_line_error(proc, code=2):
    assert proc.returncode == code and "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    return lines[0]


def digest(directory):
    return {p.relative_to(directory): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def verdicts(out):
    summary = json.loads((out / "comparison.json").read_text())
    return summary, {r["quantity"]: r["verdict"] for r in summary["records"]}


def test_two_seeds_of_one_scene_agree(runs, tmp_path):
    a, b = runs("seed1"), runs("seed2")
    before = digest(a), digest(b)
    proc = bedload_cli("compare", a, b, "--out", tmp_path / "c")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.splitlines()[-2].endswith("AGREE")
    summary, verdict = verdicts(tmp_path / "c")
    assert summary["agree"] and summary["k"] == 3.0 and summary["differing_keys"] == {}
    for q in ("q* (flux)", "q* (seam crossings)", "number_density(y)", "up_over_ustar(y)",
              "fdx_mean(y)", "fdx_std(y)", "collision_frequency(y)",
              "solid fraction of the packed bed"):
        assert verdict[q] == "agree", q
    assert verdict["bed at rest when the flow started"] == "shown"
    for name in ("comparison.csv", "bins.csv", "figures/transport.png",
                 "figures/profiles.svg"):
        assert (tmp_path / "c" / name).is_file(), name
    assert (digest(a), digest(b)) == before  # the runs are read, never written


def test_a_changed_drag_coefficient_differs(runs, tmp_path):
    proc = bedload_cli("compare", runs("seed1"), runs("drag"), "--out", tmp_path / "c",
                       "--allow-different", "fluid.cd_inf", "--no-figures")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "fluid.cd_inf differs (allowed): 0.4 in" in proc.stdout
    summary, verdict = verdicts(tmp_path / "c")
    assert not summary["agree"] and summary["differing_keys"] == {
        "fluid.cd_inf": ["0.4", "0.8"]}
    # the drag's spread and the grains' velocity profile see a doubled C_D
    assert verdict["fdx_std(y)"] == "differ" and verdict["up_over_ustar(y)"] == "differ"


def test_different_scenes_are_refused(runs, tmp_path):
    line = one_line_error(bedload_cli("compare", runs("seed1"), runs("drag"), "--out",
                                      tmp_path / "c"))
    assert "different scenes (fluid.cd_inf: 0.4 in" in line
    assert line.endswith("--allow-different fluid.cd_inf")
    assert not (tmp_path / "c").exists()
    line = one_line_error(bedload_cli("compare", runs("seed1"), runs("drag"),
                                      "--allow-different", "fluid.cdinf"))
    assert "not a scene key (did you mean 'fluid.cd_inf'?)" in line


def test_doubled_velocities_differ(runs, tmp_path):
    """A result whose frames carry twice the grains' velocities: q* by the flux doubles,
    q* by the seam crossings (positions only) does not."""
    wrong = doubled_velocities(runs("seed2"), tmp_path / "wrong")
    proc = bedload_cli("compare", runs("seed1"), wrong, "--out", tmp_path / "c",
                       "--no-figures")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    _, verdict = verdicts(tmp_path / "c")
    assert verdict["q* (flux)"] == "differ" and verdict["up_over_ustar(y)"] == "differ"
    assert verdict["q* (seam crossings)"] == "agree"


def test_user_errors_are_one_line(runs, tmp_path):
    run = runs("seed1")
    assert "two runs or more, got 1" in one_line_error(bedload_cli("compare", run))
    assert "given twice" in one_line_error(bedload_cli("compare", run, run))
    assert "no such run directory" in one_line_error(
        bedload_cli("compare", run, tmp_path / "absent"))
    link = tmp_path / "link"
    link.symlink_to(run)
    assert "symbolic link" in one_line_error(bedload_cli("compare", run, link))
    stopped = tmp_path / "stopped"
    shutil.copytree(run, stopped)
    meta = json.loads((stopped / "meta.json").read_text())
    (stopped / "meta.json").write_text(json.dumps(dict(meta, status="interrupted")))
    line = one_line_error(bedload_cli("compare", run, stopped))
    assert "not a finished run (status 'interrupted')" in line and "--resume" in line
    (stopped / "meta.json").write_text("{")
    assert "damaged (not JSON)" in one_line_error(bedload_cli("compare", run, stopped))
    line = one_line_error(bedload_cli("compare", run, runs("seed2"), "--row-bound",
                                      "inertia=x"))
    assert "ROW=FRACTION" in line


def test_engine_rows_are_named_with_their_bounds(runs, tmp_path):
    """A native result relabelled as YADE's: the same law, so it agrees, but the pair is
    judged with the rows of YADE's equivalence table that are not exact for the scene,
    those bounded by the scene with their fractions, the measured ones as unbounded until
    --row-bound gives them one."""
    relabelled = tmp_path / "yade"
    shutil.copytree(runs("seed2"), relabelled)
    meta = json.loads((relabelled / "meta.json").read_text())
    (relabelled / "meta.json").write_text(json.dumps(dict(meta, engine="yade")))
    proc = bedload_cli("compare", runs("seed1"), relabelled, "--out", tmp_path / "c",
                       "--no-figures")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "no bound for spring_caps, no_tension" in proc.stdout
    summary, _ = verdicts(tmp_path / "c")
    rows = summary["pair_rows"][str(relabelled)]
    assert rows["spring_caps"] is None and rows["no_tension"] is None
    assert 0 < rows["slip_rule"] < rows["tangential_spring"]
    q = next(r for r in summary["records"] if r["quantity"] == "q* (flux)")
    assert q["limit"] > summary["k"]  # the bounded rows widen the band of q*
    proc = bedload_cli("compare", runs("seed1"), relabelled, "--out", tmp_path / "d",
                       "--no-figures", "--row-bound", "spring_caps=0.05")
    summary, _ = verdicts(tmp_path / "d")
    assert summary["pair_rows"][str(relabelled)]["spring_caps"] == 0.05
    q = next(r for r in summary["records"] if r["quantity"] == "q* (flux)")
    assert q["unbounded_rows"] == "no_tension"
