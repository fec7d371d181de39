"""q* by the flux and by the seam crossings on constructed results with an exact answer."""

import math

import numpy as np
import pytest

from bedload.analysis.sampling import Sample
from bedload.analysis.transport import transport
from bedload.analysis.window import SPIN_UP_S, window
from bedload.errors import AnalysisError
from support.synthetic import D, scene, times, tracks, write_result


def exact_q_star(sc, speed, grains=1):
    """q = grains x grain volume x speed over the cross-section W d (the test's own)."""
    s = sc.particles.density / sc.fluid.density
    q = grains * math.pi / 6 * D**3 * speed / (sc.width * D)
    return q / math.sqrt((s - 1) * 9.81 * D**3)


def test_a_grain_at_constant_speed_gives_the_exact_q_star_by_both_methods(tmp_path):
    sc = scene()
    speed, duration = 0.5, 1.0  # 20 domain widths in 1 s, so the crossings are exact
    t = times(duration)
    x = 0.25 * sc.width + speed * t
    result = write_result(tmp_path / "r", sc, t, tracks(1, t.size, x_unwrapped=x[None, :],
                                                           y=3 * D, vx=speed))
    record = transport(Sample(result, window(result, t_from=0.0)))
    exact = exact_q_star(sc, speed)
    assert record["q_star"] == pytest.approx(exact, rel=1e-12)
    assert record["q_star_crossings"] == pytest.approx(exact, rel=1e-12)
    assert record["crossings"] == 20
    assert record["q_star_err"] == pytest.approx(0.0, abs=1e-12 * exact)
    assert (record["t_from"], record["t_to"]) == (0.0, pytest.approx(duration))


def test_grains_moving_backwards_cross_the_seam_negatively(tmp_path):
    sc = scene()
    t = times(0.4)
    speeds = np.array([[0.5], [-0.25]])
    x = 0.5 * sc.width + speeds * t[None, :]
    result = write_result(tmp_path / "r", sc, t, tracks(2, t.size, x_unwrapped=x, y=3 * D,
                                                           vx=speeds))
    record = transport(Sample(result, window(result, t_from=0.0)))
    assert record["crossings"] == 8 - 4
    assert record["q_star"] == pytest.approx(exact_q_star(sc, 0.25), rel=1e-12)
    assert record["q_star_crossings"] == pytest.approx(exact_q_star(sc, 0.25), rel=1e-12)


def _drift(tmp_path, speed):
    sc = scene()
    t = times(1.0)
    result = write_result(tmp_path, sc, t, tracks(1, t.size, x_unwrapped=0.0 * t, y=3 * D,
                                                  vx=speed(t)[None, :]))
    return transport(Sample(result, window(result, t_from=0.0)))


def test_a_window_that_is_not_steady_fails_the_stationarity_test(tmp_path):
    """A bed still speeding up (a ramp under noise) fails it, a steady one passes. The
    halves' errors take the correlation of the flux less its trend: with the trend's own
    apparent correlation they grow until this ramp passes (drift_z 2.8)."""
    noise = np.random.default_rng(1).normal(0.0, 0.05, times(1.0).size)
    record = _drift(tmp_path / "ramp", lambda t: 0.1 + 0.2 * t + noise)
    assert record["drift_z"] > 4 and not record["stationary"]
    assert record["q_star_second_half"] > record["q_star_first_half"]
    steady = _drift(tmp_path / "steady", lambda t: 0.2 + noise)
    assert abs(steady["drift_z"]) < 2 and steady["stationary"]
    assert steady["drift_limit"] == 3.0


def test_the_window_leaves_out_the_spin_up(tmp_path):
    sc = scene()
    t = times(5.0, frame=0.01)
    result = write_result(tmp_path / "r", sc, t, tracks(1, t.size, y=3 * D))
    assert window(result).t_from == pytest.approx(SPIN_UP_S)
    short = write_result(tmp_path / "s", sc, t[:51], tracks(1, 51, y=3 * D))
    assert window(short).t_from == pytest.approx(0.25)  # half of a run shorter than 2 s
    with pytest.raises(AnalysisError, match="choose --from below"):
        window(result, t_from=5.0)


def test_the_data_rule_starts_the_window_after_the_rise(tmp_path):
    """A bed whose flux rises to its rate at t = 0.8 s: the running flux (over the 0.25 s
    before) reaches half the later mean 0.13 s later, t_half = 0.93 s, and the window
    starts at t_half + max(1 s, t_half); one that rises at 2 s starts at 2 x 2.12 s (the
    default 2 s, the mutant, would average the rise); a run that never moves keeps the
    default start."""
    sc = scene()
    t = times(10.0, frame=0.01)
    for rise, start in ((0.8, 1.93), (2.0, 4.25)):
        speed = 0.3 / (1.0 + np.exp(-(t - rise) / 0.05))
        result = write_result(tmp_path / f"r{rise}", sc, t, tracks(1, t.size, y=3 * D,
                                                                    vx=speed[None, :]))
        w = window(result, t_from="spin-up")
        assert w.rule == "data" and w.t_half == pytest.approx(rise + 0.13, abs=0.015)
        assert w.t_from == pytest.approx(start, abs=0.015)
        assert "t_half" in w.record()["window_rule_text"]
    still = write_result(tmp_path / "still", sc, t, tracks(1, t.size, y=3 * D))
    assert window(still, t_from="spin-up").t_from == pytest.approx(SPIN_UP_S)
    assert window(still).rule == "default"
    with pytest.raises(AnalysisError, match="spin-up"):
        window(still, t_from="later")
