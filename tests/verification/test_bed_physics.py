"""The paper's bed (Table 1 constants, 5 x 14 loose grains on a fixed row); docs/model.md,
"Bed and packing", "Time step and stability", "Blow-up detection".

* Force balance: once packed in still water, the fixed row carries the submerged
  weight of every loose grain.
* Onset: from the unperturbed packed bed, tau* = 0.25 moves grains (q* > 0) with the
  default exposure "area"; with "centre" every surface centre lies below k_s/30 and
  nothing moves.
* Stability: `verdict` (what `bedload check` prints) agrees with what the native run
  does across dt, tangential and network modes included, and a run refuses an
  unstable dt unless forced; just past the limit a settled bed gaining energy is caught.
* Specialisation: a scene that switches a block off runs a kernel compiled without it.
"""

from __future__ import annotations

import inspect
import math

import numba
import numpy as np
import pytest

import bedload
from bedload.analysis.loads import load_on_fixed_row
from bedload.errors import BlowUpError, UnstableError
from bedload.native import kernel
from bedload.stability import describe, stability, verdict
from support.scenes import D, G, explicit_scene, paper_scene

A3 = math.pi / 6.0
STILL = {"fluid.shields": 0.0, "turbulence.enabled": False}


def test_packed_bed_rests_on_fixed_row_with_its_submerged_weight(run_scene):
    scene = paper_scene(**STILL, **{"time.dt": 2e-6, "time.packing": 0.3,
                                    "time.duration": 0.007, "output.every": 7e-5,
                                    "output.contacts": True})
    res = run_scene(scene)
    assert res.meta["packing"]["at_rest"]
    sigma, rho = scene.particles.density, scene.fluid.density
    weight = (sigma - rho) * A3 * D**3 * G * scene.n_loose  # all 69 loose grains
    fixed_ids = set(res.frames.loc[res.frames["fixed"], "id"].unique())
    assert len(fixed_ids) == 5 and scene.n_loose == 69
    c = res.contacts
    assert not (c["i"].isin(fixed_ids) & c["j"].isin(fixed_ids)).any()
    load = load_on_fixed_row(res)
    ratio = load[load.index >= 0] / weight
    # the packed bed keeps a standing vibration of ~3e-6 m/s whose contact forces
    # swing the instantaneous load by ~1 %; its time average is the weight
    print(f"\n[force balance] load / submerged weight over {len(ratio)} frames: mean "
          f"{ratio.mean():.5f}, min {ratio.min():.4f}, max {ratio.max():.4f}")
    assert ratio.mean() == pytest.approx(1.0, abs=0.01)
    assert np.all(np.abs(ratio - 1.0) < 0.03)


def transport_rate(res, scene):
    """q* = q / sqrt((s-1) g d^3), q = A3 d^3 / (W d) <sum of vx of loose grains>."""
    f = res.frames
    sheared = f[(f["t"] > 0) & ~f["fixed"]]
    q = A3 * D**3 / (scene.width * D) * sheared.groupby("t")["vx"].sum().mean()
    q_star = q / math.sqrt((scene.specific_gravity - 1.0) * G * D**3)
    return q_star, float(np.hypot(sheared["vx"], sheared["vy"]).max())


@pytest.fixture(scope="module")
def onset(run_scene_session):
    out = {}
    for exposure in ("area", "centre"):
        scene = paper_scene(**{"fluid.shields": 0.25, "fluid.exposure": exposure,
                               "time.dt": 2e-6, "time.packing": 0.3, "time.duration": 0.6,
                               "output.every": 1e-3})
        res = run_scene_session(scene)
        out[exposure] = (res, scene) + transport_rate(res, scene)
    return out


def test_onset_at_tau025_moves_grains_with_area_exposure(onset):
    res, scene, q_star, vmax = onset["area"]
    assert res.meta["packing"]["at_rest"]  # unperturbed: the bed was at rest
    print(f"\n[onset area] q* = {q_star:.4f}, max speed {vmax:.3f} m/s")
    assert q_star > 1e-3
    assert vmax > 0.05


def test_onset_with_centre_exposure_moves_nothing(onset):
    res, scene, q_star, vmax = onset["centre"]
    f = res.frames
    surface = f[(f["t"] == 0) & ~f["fixed"]].nlargest(scene.bed.columns - 1, "y")
    z0 = scene.fluid.ks_over_d * D / 30.0
    print(f"\n[onset centre] q* = {q_star:.2e}, max speed {vmax:.2e} m/s; surface centres "
          f"at y/d = {np.round(surface['y'].to_numpy() / D, 4)} < k_s/30 = {z0 / D:.4f} d")
    # why: every surface centre sits below the zero-velocity level
    assert np.all(surface["y"].to_numpy() < z0)
    assert abs(q_star) < 1e-5
    assert vmax < 1e-3
    assert onset["area"][2] > 100 * abs(q_star)


def _energy_bound(res, scene):
    """Kinetic energy of the loose grains and the potential energy they have released
    so far (no flow source: the first can never exceed the second)."""
    f = res.frames[~res.frames["fixed"]]
    y = f.pivot(index="t", columns="id", values="y")
    released = scene.weight * (y.iloc[0] - y).sum(axis=1)
    ke = res.energy.set_index("t")["ke"].reindex(released.index)
    return ke, released


PACKING_SCAN = {"time.packing": 0.06, "time.duration": 0.0, "output.every": 2e-4}


@pytest.mark.parametrize("dt", [2e-6, 3e-6])
def test_stable_dt_is_checked_stable_and_runs_bounded(run_scene, dt):
    scene = paper_scene(**PACKING_SCAN, **{"time.dt": dt})
    ok, worst = verdict(scene)
    assert ok, f"check says unstable at dt={dt}"
    res = run_scene(scene)
    assert res.meta["status"] == "finished"
    ke, released = _energy_bound(res, scene)
    print(f"\n[stable dt={dt:g}] dt_crit={worst['dt_crit']:.3g} s ({worst['kind']}); "
          f"max KE {ke.max():.3e} J, max KE / released PE {(ke / released.clip(1e-30)).max():.3f}")
    # (0.1 % slack: with the half-step velocities of leapfrog a free fall has KE
    # below the released PE; an integrator with synchronous velocities would tie)
    assert np.all(ke <= 1.001 * released + 1e-12)
    assert res.energy["vmax"].max() < 1.0  # m/s; a grain falling ~7 cm in water


@pytest.mark.parametrize("dt", [5e-6, 8e-6])
def test_unstable_dt_is_checked_unstable_and_blows_up(run_scene, dt):
    scene = paper_scene(**PACKING_SCAN, **{"time.dt": dt})
    ok, worst = verdict(scene)
    assert not ok, f"check says stable at dt={dt}"
    with pytest.raises(UnstableError):
        run_scene(scene)
    with pytest.raises(BlowUpError) as info:
        run_scene(scene, force=True)
    res = bedload.open_result(run_scene.last)  # what the run wrote before it stopped
    assert res.meta["status"] == "blown-up"
    ke, released = _energy_bound(res, scene)
    print(f"\n[unstable dt={dt:g}] dt_crit={worst['dt_crit']:.3g} s ({worst['kind']}); "
          f"{info.value}; last KE {ke.iloc[-1]:.3e} J vs released PE {released.iloc[-1]:.3e} J")
    # what was written shows energy no physical process could supply
    assert ke.iloc[-1] > released.iloc[-1]


@pytest.mark.parametrize("fraction", [0.9, 1.04, 1.15])
def test_packing_near_the_limit_is_diagnosed(run_scene, fraction):
    """The paper bed packed for 0.3 s at a fraction of check's limit: inside it the bed
    comes to rest; just past it the bed would keep vibrating on energy the integrator
    feeds it, which the energy guard catches once the bed has settled (or else the
    packing record says "not at rest" with the residual speed); further past it blows up."""
    limit = verdict(paper_scene())[1]["dt_crit"]
    scene = paper_scene(**{"time.dt": fraction * limit, "time.packing": 0.3,
                           "time.duration": 0.0, "output.every": 1e-3})
    ok, _ = verdict(scene)
    assert ok == (fraction < 1.0)
    try:
        res = run_scene(scene, force=not ok)
        outcome = res.meta["packing"]
    except BlowUpError as exc:
        outcome = str(exc)
    print(f"\n[packing at {fraction} x dt_crit = {fraction * limit:.3g} s] {outcome}")
    if fraction < 1.0:
        assert outcome["at_rest"] and outcome["vmax_final"] < 1e-5
    else:
        assert isinstance(outcome, str) and "energy growing without a source" in outcome \
            or not outcome["at_rest"] and outcome["vmax_final"] > 1e-4


def stack(loose: int, dt=None):
    """`loose` grains stacked on a fixed grain, touching, under gravity in air: ks = kn,
    sphere inertia (the fastest tangential-rotational mode against the normal one), no
    slip (mu huge) or caps. The lowest grain spins slowly at the start, which sets the
    tangential modes going."""
    bodies = [dict(x=0.02, y=0.5 * D, fixed=True)] + [
        dict(x=0.02, y=(k + 1.5) * D, omega=0.01 if k == 0 else 0.0) for k in range(loose)]
    scene = explicit_scene(bodies, **{
        "run.gravity": G, "particles.inertia": "sphere", "contact.ks": 9.45e6,
        "contact.mu": 1e6, "contact.en_max": math.inf, "contact.es_max": math.inf,
        "time.duration": 2e-3, "output.every": 1e-4})
    return scene if dt is None else scene.replace(**{"time.dt": dt})


@pytest.mark.parametrize("loose, limiting", [(1, ("fixed", "tangential")),
                                             (2, ("bodies", "network"))])
def test_check_counts_the_tangential_modes(run_scene, loose, limiting):
    """With ks = kn and sphere inertia the tangential-rotational mode is faster than the
    normal one, omega_t^2 = ks (1 + m r^2/I) / m*; on a stack the coupled network is
    faster still. check's limit is where a run turns unstable: 0.95 of it runs bounded,
    1.05 of it blows up."""
    table = stability(stack(loose))
    ok, worst = verdict(stack(loose))
    # one contact: its network mode is its tangential mode
    row = table[(table["kind"] == limiting[0]) & (table["mode"] == limiting[1])]
    assert float(row["dt_crit"].iloc[0]) == pytest.approx(worst["dt_crit"], rel=1e-9)
    normal = table[(table["mode"] == "normal")]["dt_crit"].min()
    assert worst["dt_crit"] < 0.8 * normal  # the normal rows alone would be unsafe here
    below = run_scene(stack(loose, 0.95 * worst["dt_crit"]))
    assert below.meta["status"] == "finished" and below.energy["vmax"].max() < 1e-3
    with pytest.raises(BlowUpError):
        run_scene(stack(loose, 1.05 * worst["dt_crit"]), force=True)
    print(f"\n[stack of {loose}] {describe(worst)}; normal modes alone {normal:.3g} s; "
          f"vmax at 0.95 of it {below.energy['vmax'].max():.2e} m/s")


# -- specialisation -------------------------------------------------------------------

BLOCKS = ("fluid", "turb", "friction", "cap_n", "cap_s", "weight")


@pytest.fixture
def kernel_calls(monkeypatch):
    """Records the numba types of the arguments of every kernel call."""
    names = list(inspect.signature(kernel.advance.py_func).parameters)
    real = kernel.advance
    calls = []

    def spy(*args):
        types = tuple(numba.typeof(a) for a in args)
        if types not in calls:
            calls.append(types)
        return real(*args)

    monkeypatch.setattr(kernel, "advance", spy)
    yield names, calls, real


def _block_types(names, types):
    return {b: str(types[names.index(b)]) for b in BLOCKS}


def test_kernel_is_specialised_to_the_blocks_a_scene_uses(run_scene, kernel_calls):
    names, calls, real = kernel_calls
    # a packing-only bed: no fluid, hence no turbulence; contacts, caps and weight on
    packing_only = paper_scene(**{"fluid.enabled": False, "turbulence.enabled": False,
                                  "time.dt": 2e-6, "time.packing": 0.002,
                                  "time.duration": 0.0, "output.every": 1e-3})
    res = run_scene(packing_only)
    assert "fdx" not in res.frames.columns and "fdy" not in res.frames.columns
    (types,) = calls
    assert types in real.signatures  # the dispatcher compiled exactly this specialisation
    got = _block_types(names, types)
    assert got["fluid"] == "none" and got["turb"] == "none"
    assert all(got[b] != "none" for b in ("friction", "cap_n", "cap_s", "weight"))

    # every optional block off: no fluid, no friction, no caps, no gravity
    calls.clear()
    bare = explicit_scene([dict(x=0.01, y=0.01, vx=0.1), dict(x=0.02, y=0.01)],
                          **{"contact.mu": 0.0, "contact.en_max": math.inf,
                             "contact.es_max": math.inf, "time.duration": 1e-6})
    run_scene(bare)
    (types,) = calls
    assert types in real.signatures
    assert all(t == "none" for t in _block_types(names, types).values())

    # the full paper scene: the sheared stage carries every block
    calls.clear()
    full = paper_scene(**{"time.dt": 2e-6, "time.packing": 0.002, "time.duration": 0.002,
                          "output.every": 1e-3})
    res = run_scene(full)
    assert {"fdx", "fdy"} <= set(res.frames.columns)
    sheared = [t for t in calls if _block_types(names, t)["turb"] != "none"]
    assert len(sheared) == 1 and sheared[0] in real.signatures
    got = _block_types(names, sheared[0])
    print("\n[specialisation] full scene: " + ", ".join(f"{k}={v[:24]}" for k, v in got.items()))
    assert all(v != "none" for v in got.values())
    # its packing stage is still water without turbulence: turb is left out there
    packing = [t for t in calls if _block_types(names, t)["turb"] == "none"]
    assert packing and _block_types(names, packing[0])["fluid"] != "none"
