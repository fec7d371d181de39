"""bedload.crosscheck.evidence: a run is "blew-up" only where its own record shows it. Each
synthetic outcome below is one the suites used to get wrong (any run that did not finish
counted as a blow-up, so a crash or a time-out agreed with a predicted instability).
And suite 5's bisection on synthetic predicates, where the boundary is known."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from bedload.crosscheck.context import Outcome
from bedload.crosscheck.evidence import (allowed_failure, allowed_failures, classify,
                                         expected_frames, log_evidence)
from bedload.crosscheck.stiffness import (Bisection, Column, column_scene, locate, predicted,
                                          scene_at)
from bedload.crosscheck.tolerances import ToleranceError
from bedload.stability import blow_up_bounds

FIXED = Column("fixed", 0.1, "n/a")

# what Debian's LIGGGHTS wrote when the small bed's step was twice its limit: atoms leave
# the box through its fixed y walls and are dropped; with every loose grain gone, the
# next run stops on an error that alone says nothing of why
LIGGGHTS_LOST = """\
    Step    Atoms         KinEng
       0       11              0
    2150       11  6.6794355e-06
    4300       11  1.2356019e-05
    6450        4     0.10729086
    8600        3              0
Loop time of 0.492177 on 1 procs for 25800 steps with 3 atoms
run 4300
ERROR: Atom types must start from 1 for granular simulations (./src/properties.cpp:120)
"""
LIGGGHTS_CRASH = """\
    Step    Atoms         KinEng
       0       11              0
    2150       11  6.6794355e-06
    4300       11  1.2356019e-05
Loop time of 0.1 on 1 procs for 4300 steps with 11 atoms
ERROR: Cannot open file bodies.data (./src/read_data.cpp:1015)
"""


def scene():
    return scene_at(FIXED, 0.5 * predicted(column_scene(FIXED))[0])


def frames_of(sc, n_frames=None, speed=1e-4, drop=None):
    """A result whose frames follow the scene's schedule (or stop after n_frames), the
    loose grain moving at `speed`; `drop`: a particle left out of the last frame."""
    due = expected_frames(sc)
    n_frames = due if n_frames is None else n_frames
    t = np.arange(n_frames) * sc.output.every
    rows = []
    for k, tk in enumerate(t):
        for i, fixed in enumerate((True, False)):
            if drop is not None and k == n_frames - 1 and i == drop:
                continue
            rows.append(dict(t=tk, id=i, x=0.0075, y=-0.005 + 0.005 * i, vx=0.0,
                             vy=0.0 if fixed else speed, omega=0.0, fixed=fixed))
    frames = pd.DataFrame(rows)
    contacts = pd.DataFrame(dict(t=t, i=0, j=1, overlap=1e-8))
    energy = pd.DataFrame(dict(t=t, ke=0.0, vmax=speed))
    return SimpleNamespace(frames=frames, contacts=contacts, energy=energy, meta={})


def outcome(code="liggghts", status="finished", result=None, error="", run_dir=None,
            sc=None):
    sc = scene() if sc is None else sc
    return Outcome("cell", code, sc, status, result, error, 1.0,
                   Path(run_dir) if run_dir else Path("/nonexistent"))


def test_a_timeout_is_timed_out_never_a_blow_up(tmp_path):
    sc = scene()
    fast = frames_of(sc, speed=100.0)  # even where the frames it left look diverged
    o = outcome("yade", "failed", fast, "YADE timed out after 22.089 s (log x/yade.log):",
                tmp_path, sc)
    kind, evidence = classify(o)
    assert kind == "timed-out" and "timed out" in evidence


def test_an_engine_crash_without_a_sign_of_divergence_is_failed(tmp_path):
    (tmp_path / "liggghts.log").write_text(LIGGGHTS_CRASH)
    o = outcome("liggghts", "failed", None, "LIGGGHTS failed with exit code 1 (log x)",
                tmp_path)
    assert classify(o) == ("failed", "LIGGGHTS failed with exit code 1 (log x)")


def test_liggghts_atoms_lost_from_its_thermo_table_is_a_blow_up(tmp_path):
    (tmp_path / "liggghts.log").write_text(LIGGGHTS_LOST)
    o = outcome("liggghts", "failed", None, "LIGGGHTS failed with exit code 1 (log x)",
                tmp_path)
    kind, evidence = classify(o)
    assert kind == "blew-up" and "11 -> 4 at step 6450" in evidence


def test_liggghts_lost_atoms_error_and_yade_speed_check_are_blow_ups():
    assert log_evidence("liggghts", "x\nERROR: Lost atoms: original 11 current 9 "
                                    "(./src/thermo.cpp:445)\n").startswith(
        "liggghts log: ERROR: Lost atoms: original 11 current 9")
    line = "bedload-engine-blow-up: speed 118.6 m/s at step 1037 beyond the bound 58.8 m/s"
    assert log_evidence("yade", f"Using python\n{line}\n") == f"yade log: {line}"
    assert log_evidence("yade", "bedload-engine-done: steps 100\n") == ""
    assert log_evidence("liggghts", LIGGGHTS_CRASH) == ""


def test_short_frames_are_failed_not_finished():
    sc = scene()
    due = expected_frames(sc)
    kind, evidence = classify(outcome("yade", "finished", frames_of(sc, due - 3), sc=sc))
    assert kind == "failed" and f"{due - 3} frames of the {due} due" in evidence
    kind, evidence = classify(outcome("liggghts", "finished", frames_of(sc, drop=1), sc=sc))
    assert kind == "failed" and "holds 1 of 2 particles" in evidence


def test_a_finished_run_past_the_speed_bound_is_a_blow_up_and_a_sound_one_finished():
    sc = scene()
    bound = math.sqrt(blow_up_bounds(sc).speed2)
    kind, evidence = classify(outcome("yade", "finished", frames_of(sc, speed=2 * bound),
                                      sc=sc))
    assert kind == "blew-up" and "beyond the blow-up bound" in evidence
    assert classify(outcome("yade", "finished", frames_of(sc), sc=sc)) == ("finished", "")


def test_the_native_diagnosis_and_a_refusal_are_what_they_say():
    msg = "blow-up at t = 0.01 s: particle 3 shows a speed beyond the bound (11 m/s)"
    assert classify(outcome("native", "blown-up", None, msg)) == ("blew-up", msg)
    assert classify(outcome("native", "refused", None, "time.dt = 2e-05 s is past"))[0] \
        == "refused"


def test_blow_up_bounds_are_the_native_models():
    from bedload.native.run import NativeModel
    sc = scene()
    assert tuple(blow_up_bounds(sc)) == tuple(NativeModel(sc).bounds)


def test_allowed_failures_need_a_reason_and_the_shipped_list_loads(tmp_path):
    for entry in allowed_failures():
        assert entry["reason"].strip()
    good = tmp_path / "good.toml"
    good.write_text('[[allowed]]\nsuite = "stiffness"\nscene = "paper-dt-2e-5"\n'
                    'code = "yade"\nreason = "a reason"\n')
    entries = allowed_failures(good)
    assert allowed_failure("stiffness", "paper-dt-2e-5", "yade", entries) == "a reason"
    assert allowed_failure("stiffness", "paper-dt-2e-5", "liggghts", entries) == ""
    bad = tmp_path / "bad.toml"
    bad.write_text('[[allowed]]\nsuite = "stiffness"\nscene = "x"\ncode = "yade"\n')
    with pytest.raises(ToleranceError, match="lacks reason"):
        allowed_failures(bad)


# -- the bisection ------------------------------------------------------------------------
@pytest.mark.parametrize("prediction", [1.0, 1.234, 1.25, 3.0, 0.1])
def test_the_bisection_locates_a_known_boundary_to_two_percent(prediction):
    limit = 1.234
    b = locate(lambda dt: "stable" if dt < limit else "blew-up", prediction)
    assert b.status == "located"
    assert b.lo < limit <= b.hi and b.hi / b.lo <= 1.02
    assert abs(b.observed / limit - 1.0) <= 0.01
    assert len(b.runs) <= 16


def test_the_bisection_from_a_right_prediction_takes_a_few_runs():
    b = locate(lambda dt: "stable" if dt < 1.234 else "blew-up", 1.234 * 0.995)
    assert b.status == "located" and len(b.runs) <= 3


def test_a_time_out_leaves_the_boundary_undecided_and_a_crash_failed():
    b = locate(lambda dt: "stable" if dt < 1.0 else "timed-out", 0.9)
    assert b.status == "undecided" and math.isnan(b.observed)
    b = locate(lambda dt: "stable" if dt < 1.0 else "failed", 0.9)
    assert b.status == "failed"


def test_a_predicate_that_is_not_monotone_is_named():
    b = Bisection(1.0)
    b.tell(1.0, "blew-up")
    b.tell(1.1, "stable")
    assert b.status == "non-monotone"


def test_an_inaccurate_run_counts_as_past_the_limit():
    b = locate(lambda dt: "stable" if dt < 2.0 else "inaccurate", 2.0)
    assert b.status == "located" and b.lo < 2.0 <= b.hi
