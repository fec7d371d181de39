"""The mutants of the verification (bedload.crosscheck.mutants): each changes only the
engine's scene, and the harness reports a mutant no test fails as survived."""

from __future__ import annotations

import math

from bedload.crosscheck import mutants
from support.scenes import explicit_scene, small_bed


def test_a_mutant_changes_the_engine_scene_only():
    scene = small_bed()
    kn = mutants.BY_NAME["kn-x1.3"]
    native, forced = mutants.mutate(kn, "yade", "native", scene)
    assert native is scene and not forced
    other, _ = mutants.mutate(kn, "yade", "liggghts", scene)
    assert other is scene
    wrong, forced = mutants.mutate(kn, "yade", "yade", scene)
    assert wrong.contact.kn == 1.3 * scene.contact.kn and not forced
    assert mutants.mutate(None, "yade", "yade", scene) == (scene, False)


def test_every_mutant_changes_what_it_names():
    bed = small_bed()
    free = explicit_scene([dict(x=0.01, y=0.01)])
    changed = {m.name: m.change(bed) for m in mutants.MUTANTS}
    assert changed["inertia-swapped"].particles.inertia != bed.particles.inertia
    assert changed["damping-sqrt2"].contact.eta_n == bed.contact.eta_n * math.sqrt(2.0)
    assert changed["drag-10pc"].fluid.cd_inf == 1.1 * bed.fluid.cd_inf
    assert not changed["turbulence-off"].turbulence_on
    assert changed["friction-halved"].contact.mu == 0.5 * bed.contact.mu
    assert changed["width-short"] is None  # a bed fills its width
    narrow = mutants.BY_NAME["width-short"].change(free)
    assert math.isclose(narrow.width, free.width - free.particles.diameter)
    fast = changed["dt-twice-stable"]
    assert fast.time.dt > bed.time.dt and mutants.BY_NAME["dt-twice-stable"].force
    # a mutant whose physics the scene lacks leaves it alone (the engine gets the scene)
    assert mutants.BY_NAME["drag-10pc"].change(free) is None


def test_a_mutant_no_test_fails_survives(tmp_path):
    """The harness's negative control: a suite run that passes leaves the mutant alive,
    and the score says so; one that fails kills it, naming the failed test."""
    def passing(suites, engine, mutant, where):
        return dict(passed=True, records=[dict(suite="impacts", test="t", quantity="q",
                                               status="pass")])

    def failing(suites, engine, mutant, where):
        return dict(passed=False, records=[dict(suite="impacts", test="pair",
                                                quantity="restitution", status="fail")])

    alive = mutants.run(["kn-x1.3"], ["yade"], tmp_path / "a", passing)
    assert alive["survived"] == 1 and alive["killed"] == 0
    assert "mutation score: 0 killed, 1 survived" in mutants.table(alive)
    dead = mutants.run(["kn-x1.3"], ["yade"], tmp_path / "b", failing)
    assert dead["killed"] == 1 and dead["mutants"][0]["killed_by"] == \
        ["impacts/pair: restitution"]
    assert (tmp_path / "b" / "mutants.json").is_file()


def test_a_mutant_an_engine_cannot_carry_is_not_run_there(tmp_path):
    """LIGGGHTS' input has no rotational inertia: the swap is not run in it (it would
    survive as an unchanged input), and the output says why."""
    ran = []

    def failing(suites, engine, mutant, where):
        ran.append(engine)
        return dict(passed=False, records=[dict(suite="impacts", test="t",
                                                quantity="q", status="fail")])

    result = mutants.run(["inertia-swapped"], ["yade", "liggghts"], tmp_path, failing)
    assert ran == ["yade"] and result["killed"] == 1 and result["survived"] == 0
    assert result["not_applicable"][0]["engine"] == "liggghts"
    assert "n/a" in mutants.table(result)
