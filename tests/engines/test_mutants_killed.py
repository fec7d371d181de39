"""The verification verified in CI, on a quick subset: a wrong input given to one engine
fails the test that should catch it, and the same cases without the mutant pass (the
control: a kill is the mutant's doing, not a test that always fails). The full set is
`bedload crosscheck --mutants` (docs/crosscheck.md, "Mutants")."""

from __future__ import annotations

import pytest

from bedload.crosscheck.mutants import BY_NAME
from bedload.crosscheck.runner import crosscheck
from support.engines import need

pytestmark = pytest.mark.engine

CASES = [  # (mutant, engine, the cases it runs, the test that must fail)
    ("kn-x1.3", "yade", ["restitution-e0.5-clip"], ("impacts", "contact duration")),
    ("drag-10pc", "liggghts", ["settling"], ("forcing", "settling velocity")),
    ("width-short", "yade", ["carried"], ("forcing", "wrapped position against native")),
    ("turbulence-off", "yade", ["turbulent"], ("forcing", "velocity against native (max / u*)")),
]


@pytest.mark.parametrize("engine", ["yade", "liggghts"])
def test_the_control_passes(engine, tmp_path):
    need(engine)
    cases = sorted({c for _, e, cs, _ in CASES if e == engine for c in cs})
    summary = crosscheck(cases, ("native", engine), quick=True, out=tmp_path)
    assert summary["passed"], [r for r in summary["records"] if r["status"] == "fail"]


@pytest.mark.parametrize("name,engine,cases,killer", CASES, ids=[c[0] for c in CASES])
def test_the_mutant_is_killed(name, engine, cases, killer, tmp_path):
    need(engine)
    summary = crosscheck(cases, ("native", engine), quick=True, out=tmp_path,
                         mutant=BY_NAME[name], mutant_engine=engine)
    assert not summary["passed"]
    failed = {(r["suite"], r["quantity"]) for r in summary["records"]
              if r["status"] == "fail"}
    assert killer in failed, failed
    # the native model ran the right scene: none of its records fails
    assert not [r for r in summary["records"] if r["status"] == "fail" and
                r["code"] == "native"]
