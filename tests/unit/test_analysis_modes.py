"""Moving modes on constructed trajectories: a parabola is saltation, a long contact-free
flight suspension, a small-amplitude motion in contact sheet flow, an upward-accelerating
flight transition, a still grain rests; and the layers they make."""

import numpy as np

from bedload.analysis import analyze
from bedload.analysis.modes import RESTING, SALTATION, SHEET, SUSPENSION, TRANSITION
from support.synthetic import D, FRAME, scene, times, tracks, write_result

G_EFF = 9.81 * 1.65 / 3.15  # submerged weight over the grain's inertia with added mass


def hops(t, y0, accel, speed=0.3):
    """Repeated flights from y0: vertical acceleration accel(tau) from take-off at 0.6 m/s,
    integrated frame by frame; each landing (the frame back at y0 or below) is touched."""
    y = np.empty(t.size)
    vy = np.empty(t.size)
    touched = np.zeros(t.size, bool)
    y[0], vy[0], tau = y0, 0.6, 0.0
    for k in range(1, t.size):  # building the test's trajectory, not analysing it
        tau += FRAME
        vy[k] = vy[k - 1] + accel(tau) * FRAME
        y[k] = y[k - 1] + 0.5 * (vy[k] + vy[k - 1]) * FRAME
        if y[k] <= y0:
            y[k], vy[k], tau, touched[k] = y0, 0.6, 0.0, True
    return dict(x_unwrapped=speed * t, y=y, vx=np.full(t.size, speed), vy=vy, touched=touched)


def grains(t, which):
    w = 2 * np.pi / 0.25
    motions = dict(
        saltation=hops(t, 1.0 * D, lambda tau: -G_EFF),
        suspension=dict(x_unwrapped=1.5 * t, y=(10 + 2 * np.sin(w * t)) * D,
                        vx=np.full(t.size, 1.5), vy=2 * D * w * np.cos(w * t)),
        sheetflow=dict(x_unwrapped=0.05 * t, y=(-1 + 0.2 * np.abs(np.sin(w * t))) * D,
                   vx=np.full(t.size, 0.05), vy=0.2 * D * w * np.cos(w * t),
                   touched=np.ones(t.size, bool)),
        rest=dict(y=np.full(t.size, -3.0 * D), touched=np.ones(t.size, bool)),
        transition=hops(t, 14.0 * D, lambda tau: 6.0 if tau < 0.04 else -G_EFF),
    )
    chosen = [motions[k] for k in which]
    return tracks(len(chosen), t.size, **{k: np.stack([m.get(k, np.zeros(t.size))
                                                        for m in chosen])
                                          for k in ("x_unwrapped", "y", "vx", "vy", "touched")})


def test_a_parabola_is_saltation(tmp_path):
    t = times(1.0)
    a = analyze(write_result(tmp_path / "r", scene(), t, grains(t, ["saltation"])), t_from=0.0)
    modes = a.trajectories.step_mode[0, 1:]
    assert np.all(modes == SALTATION)
    assert set(a.segments["mode"]) == {"saltation"}
    visited = a.profiles["p_saltation"].notna()
    assert visited.sum() >= 4 and np.allclose(a.profiles.loc[visited, "p_saltation"], 1.0)


def test_each_motion_gets_its_mode(tmp_path):
    t = times(1.0)
    which = ["saltation", "suspension", "sheetflow", "rest", "transition"]
    a = analyze(write_result(tmp_path / "r", scene(), t, grains(t, which)), t_from=0.0)
    modes = a.trajectories.step_mode[:, 1:]
    assert np.all(modes[1] == SUSPENSION)
    assert np.all(modes[2] == SHEET)
    assert np.all(modes[3] == RESTING)
    lifted = grains(t, ["transition"])
    rising = (np.diff(lifted["vy"][0]) > 0) & ~lifted["touched"][0, 1:]  # not at landings
    assert np.all(modes[4][rising] == TRANSITION) and np.all(modes[4][~rising] == SALTATION)
    assert a.segments.groupby("id")["mode"].first().tolist() == which[:4] + ["saltation"]


def test_layers_of_separate_modes_are_whole_and_pure(tmp_path):
    t = times(1.0)
    a = analyze(write_result(tmp_path / "r", scene(), t,
                             grains(t, ["saltation", "suspension", "sheetflow", "rest"])),
                t_from=0.0)
    layers = a.layers.set_index(["mode", "definition"])
    for mode, (lo, hi) in dict(suspension=(8.0, 12.0), sheetflow=(-1.0, -0.8)).items():
        whole, pure = layers.loc[(mode, "whole")], layers.loc[(mode, "pure")]
        assert whole["thickness_over_d"] == pure["thickness_over_d"] > 0
        assert whole["bottom_over_d"] <= lo and whole["top_over_d"] >= hi
        assert whole["top_over_d"] - whole["bottom_over_d"] <= hi - lo + 1.0
    assert layers.loc[("transition", "whole"), "thickness_over_d"] == 0.0
    assert a.measurements.set_index("quantity").loc["coexist_saltation_suspension",
                                                    "value"] == 0.0
