"""`bedload compare` sees an engine given a wrong input (a mutant of
bedload.crosscheck.mutants): one short sheared scene run natively, in YADE as it is,
and in YADE with the mutant, each engine's run compared with the native one.

Which mutant: the one whose effect a short run resolves best. Against YADE every profile
bin's error carries the bounds of YADE's rows (bedload.crosscheck.sheared.scene_bounds),
so the scene's contacts are soft (kn = 1e5 N/m, the stiffness map's) to keep the
shear spring's first-step bound, omega_0 dt / pi, at 0.05 of q* (0.19 at Table 1's kn
and dt = 2e-6 s). Measured with this module's comparison, each mutant's run made
natively and relabelled as YADE's (meta.json's engine) so that YADE's rows apply: over
the window here (1.0 s of flow averaged from 0.2 s), drag-10pc, friction-halved,
kn-x1.3, damping-sqrt2 and inertia-swapped agree in every quantity (fdx_std(y)'s
chi2/ndof 0.32-0.52 against bounds of 1.9); turbulence-off, which takes the turbulent
part of the drag away, changes the drag's spread: fdx_std(y)'s chi2/ndof 3.5 against
its bound 2.0 (2.2 of 2.3 over 0.5 s, 5.1 of 1.9 over 1.3 s), where two seeds give 0.8
of 1.95; q* (flux) cannot see it in this window (|z| 1.2 of 4.5). So turbulence-off.
In YADE itself, here: unmutated, fdx_std(y) 0.52 of its bound 1.95 (agree); with the
mutant, 3.41 of 1.97 (differ), a margin of 1.7 times the bound; the test asks for 1.2.
One module, about a minute on two cores (the engine runs two at a time).
"""

from __future__ import annotations

import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

import bedload
from bedload import Scene
from bedload.crosscheck.compare_runs import differing_keys
from bedload.crosscheck.mutants import BY_NAME, mutate
from bedload.crosscheck.variants import engine_equivalent
from bedload.results import open_result
from support.engines import need

pytestmark = pytest.mark.engine

MUTANT = BY_NAME["turbulence-off"]
# the paper's grains on soft contacts in a bed of 3 layers at tau* = 1.5, under the
# engine-equivalent law (no rows without a bound from the scene), dt = 0.2 dt_crit
SCENE = engine_equivalent(Scene().replace(**{
    "fluid.shields": 1.5, "bed.layers": 3, "contact.kn": 1e5, "contact.ks": 2.5e4,
    "time.dt": 5e-6, "time.packing": 0.15, "time.duration": 1.0,
    "output.collisions": True}))
T_FROM = 0.2


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """{name: run directory}: native, YADE, and YADE given the mutant's scene (as the
    cross-check's mutants are given: bedload.crosscheck.mutants.mutate)."""
    need("yade")
    root = tmp_path_factory.mktemp("compare-mutant")
    wrong, forced = mutate(MUTANT, "yade", "yade", SCENE)
    assert wrong is not SCENE and not forced
    planned_scenes = {"native": (SCENE, "native"), "yade": (SCENE, "yade"),
            "yade-mutant": (wrong, "yade")}
    with ThreadPoolExecutor(max_workers=2) as pool:  # the engines as subprocesses
        done = {name: pool.submit(bedload.run, scene, engine=code, out=root / name)
                for name, (scene, code) in planned_scenes.items()}
        return {name: future.result().dir for name, future in done.items()}


def compare(ref, run, out, *allowed):
    proc = subprocess.run([sys.executable, "-m", "bedload.cli", "compare", ref, run,
                           "--from", str(T_FROM), "--no-figures", "--out", out,
                           *(("--allow-different", *allowed) if allowed else ())],
                          capture_output=True, text=True)
    summary = json.loads((out / "comparison.json").read_text())
    return proc, {r["quantity"]: r for r in summary["records"]}


def test_the_engine_as_it_is_agrees(runs, tmp_path):
    proc, records = compare(runs["native"], runs["yade"], tmp_path / "c")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert records["fdx_std(y)"]["verdict"] == "agree"
    assert "tangential_spring" in records["fdx_std(y)"]["rows"]


def test_the_engine_with_the_mutant_differs(runs, tmp_path):
    """The engine's run records the scene it was given: the mutant's key differs from
    the reference's, and is allowed, so that the numbers are judged."""
    keys = differing_keys([SCENE, open_result(runs["yade-mutant"]).scene])
    assert list(keys) == ["turbulence.enabled"]
    proc, records = compare(runs["native"], runs["yade-mutant"], tmp_path / "c", *keys)
    print(proc.stdout[-3000:])
    assert proc.returncode == 1, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert proc.stdout.splitlines()[-2].endswith("DIFFER")
    spread = records["fdx_std(y)"]
    assert spread["verdict"] == "differ"
    assert spread["statistic"] > 1.2 * spread["limit"], spread
