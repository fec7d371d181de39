"""The cap tally (kernel.TALLY): the kernel counts every contact step in which a cap
holds e_n or e_s, and the contacts that ever reach a cap, where frames cannot see them
(an impact lasts about 1e-5 s). Checked against the contact output written at every
step of single impacts, and against the undamped impact's closed-form peak spring
force, which says whether the cap must bind at all."""

from __future__ import annotations

import copy
import math
import types

import numpy as np
import pytest

from bedload.crosscheck.sheared import cap_binding
from support.scenes import D, explicit_scene

DT = 2e-7
V = 0.2  # m/s, the approach speed


def impact(run_scene, vy=0.0, **dotted):
    """An undamped impact of a grain on a fixed grain along x (tangential speed vy), one
    frame per step. Returns (the stage's cap record, the contact rows, the steps whose
    positions overlap (a contact step: the kernel sees the overlap at the start of a
    step, the frame after it; the first and last frames are apart), the scene)."""
    bodies = [dict(x=0.01, y=0.01, fixed=True),
              dict(x=0.01 + D + 3 * V * DT, y=0.01, vx=-V, vy=vy)]
    probe = explicit_scene(bodies, **{"contact.eta_n": 0.0, "contact.eta_s": 0.0,
                                      **dotted})
    t_c = math.pi * math.sqrt(probe.mass / probe.contact.kn)
    scene = probe.replace(**{"time.dt": DT, "time.duration": 3.0 * t_c, "output.every": DT,
                             "output.contacts": True})
    res = run_scene(scene)
    f = res.frames
    a, b = f[f["id"] == 0].reset_index(), f[f["id"] == 1].reset_index()
    apart = np.hypot(b["x_unwrapped"] - a["x_unwrapped"], b["y"] - a["y"])
    assert apart.iloc[0] > D and apart.iloc[-1] > D
    overlapping = int((apart < D).sum())
    return res.meta["stages"]["sheared"].get("caps"), res.contacts, overlapping, scene


def peak_spring(scene) -> float:
    """The undamped impact's largest e_n: kn times the largest overlap V / omega_n."""
    return V * math.sqrt(scene.mass * scene.contact.kn)


@pytest.mark.parametrize("share", [0.5, 0.9])
def test_a_cap_below_the_peak_holds_e_n_in_the_steps_the_output_shows(run_scene, share):
    probe = impact(run_scene, **{"contact.en_max": math.inf})[3]
    cap = share * peak_spring(probe)
    caps, contacts, overlapping, _ = impact(run_scene, **{"contact.en_max": cap})
    at_cap = int((contacts["e_n"] >= cap * (1 - 1e-12)).sum())
    assert at_cap > 0
    assert caps["held_n_steps"] == at_cap
    assert caps["contacts"] == 1 and caps["contacts_capped"] == 1
    # a capped spring unloads to zero before the overlap ends: the steps whose joint
    # would pull (eq. 11) hold no force and no output row, yet are contact steps
    assert caps["contact_steps"] == overlapping > len(contacts)
    assert caps["held_n_fraction"] == pytest.approx(at_cap / caps["contact_steps"])


def test_a_cap_above_the_peak_never_binds(run_scene):
    probe = impact(run_scene, **{"contact.en_max": math.inf})[3]
    caps, contacts, overlapping, _ = impact(
        run_scene, **{"contact.en_max": 1.05 * peak_spring(probe)})
    assert caps["contacts"] == 1 and caps["contact_steps"] == overlapping > 0
    assert caps["held_n_steps"] == 0 and caps["contacts_capped"] == 0


def test_the_tangential_cap_is_counted_apart(run_scene):
    """A grazing impact with friction too high to slip: e_s grows until its cap holds
    it, while e_n stays below its own."""
    caps, contacts, _, scene = impact(run_scene, vy=0.2, **{
        "contact.mu": 10.0, "contact.es_max": 0.05, "contact.en_max": math.inf})
    at_cap = int((contacts["e_s"].abs() >= scene.contact.es_max * (1 - 1e-12)).sum())
    assert at_cap > 0 and caps["held_s_steps"] == at_cap
    assert caps["held_n_steps"] == 0 and caps["contacts_capped"] == 1


def test_no_caps_no_tally(run_scene):
    caps, contacts, _, _ = impact(run_scene, **{"contact.en_max": math.inf,
                                                "contact.es_max": math.inf})
    assert caps is None and len(contacts) > 0


def test_a_checkpoint_with_a_negative_tally_is_refused():
    from bedload.errors import RunDirError
    from bedload.native.run import NativeModel, check_checkpoint
    from bedload.schedule import schedule
    scene = explicit_scene([dict(x=0.01, y=0.01), dict(x=0.02, y=0.01)])
    model = NativeModel(scene)
    saved = dict(model.state(), stage=np.int64(0), done=np.int64(0),
                 energy_guard=np.full(6, np.nan), wall=np.float64(0.0))
    check_checkpoint(saved, model, schedule(scene).stages, "ckpt")
    saved["cap_tally"] = -np.ones_like(model.tally)
    with pytest.raises(RunDirError, match="cap_tally is negative"):
        check_checkpoint(saved, model, schedule(scene).stages, "ckpt")


def test_the_sheared_suite_reads_the_tally_and_a_wrong_one_changes_its_table(run_scene):
    """crosscheck's cap_binding gives the sheared suite's table the tally's shares; the
    mutants (the tally removed, moved to the packing stage, or that of a run whose cap
    never binds) each change the table."""
    probe = impact(run_scene, **{"contact.en_max": math.inf})[3]
    cap = 0.5 * peak_spring(probe)
    res = run_scene(impact(run_scene, **{"contact.en_max": cap})[3])
    caps = res.meta["stages"]["sheared"]["caps"]
    at_cap = int((res.contacts["e_n"] >= cap * (1 - 1e-12)).sum())
    table = cap_binding(res)
    assert table == {"cap_n_binding": pytest.approx(at_cap / caps["contact_steps"]),
                     "cap_s_binding": 0.0, "capped_contacts": 1.0}

    def mutant(change):
        meta = copy.deepcopy(res.meta)
        change(meta["stages"])
        return cap_binding(types.SimpleNamespace(meta=meta))

    removed = mutant(lambda st: st["sheared"].pop("caps"))
    moved = mutant(lambda st: st.setdefault("packing", {})
                   .update(caps=st["sheared"].pop("caps")))
    for wrong in (removed, moved):
        assert all(math.isnan(v) for v in wrong.values())
    above = impact(run_scene, **{"contact.en_max": 2 * peak_spring(probe)})[3]
    never = cap_binding(run_scene(above))
    assert never["cap_n_binding"] == 0.0 != table["cap_n_binding"]
    assert never["capped_contacts"] == 0.0
