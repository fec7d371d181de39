"""Profiles on constructed results: a uniform lattice gives the exact number density and
solid fraction, rows at known speeds and forces the exact velocity and drag profiles."""

import math

import numpy as np
import pytest

from bedload.analysis import analyze
from bedload.analysis.transport import q_scale
from support.synthetic import COLUMNS, D, scene, times, tracks, write_result

ROWS = np.arange(-6, 10)  # lattice rows at y/d = k + 0.25: every second 0.5 d bin holds one


def lattice(tmp_path, duration=1.0, **columns):
    sc = scene()
    t = times(duration)
    n = COLUMNS * ROWS.size
    row_y = np.repeat(ROWS + 0.25, COLUMNS)[:, None] * D
    x = np.tile((np.arange(COLUMNS) + 0.5) * D, ROWS.size)[:, None] + 0 * t
    cols = dict(x_unwrapped=x, y=row_y, **{k: v(row_y) for k, v in columns.items()})
    return sc, write_result(tmp_path / "r", sc, t, tracks(n, t.size, **cols))


def strip_area(half):
    """Area of a disk of diameter 1 within +-half of its centre line, by quadrature."""
    s = np.linspace(-half, half, 200001)
    chord = 2 * np.sqrt(np.maximum(0.25 - s**2, 0.0))
    return float(np.sum((chord[1:] + chord[:-1]) / 2 * np.diff(s)))


def test_a_uniform_lattice_gives_the_exact_number_density_and_solid_fraction(tmp_path):
    sc, result = lattice(tmp_path)
    p = analyze(result, t_from=0.0).profiles
    rows = np.isclose((p["y_over_d"] - 0.25) % 1.0, 0.0)
    n, phi = p["number_density"], p["solid_fraction"]
    assert np.allclose(n[rows], COLUMNS / (COLUMNS * 0.5), rtol=1e-12)
    assert np.allclose(n[~rows], 0.0)
    assert (n * 0.5 * COLUMNS).sum() == pytest.approx(COLUMNS * ROWS.size, rel=1e-12)
    assert np.allclose(phi[rows], COLUMNS * strip_area(0.25) / (COLUMNS * 0.5), rtol=1e-6)
    between = COLUMNS * (math.pi / 4 - strip_area(0.25)) / 2 / (COLUMNS * 0.5)
    inner = ~rows & (p["y_over_d"] > ROWS[0]) & (p["y_over_d"] < ROWS[-1] + 0.25)
    assert np.allclose(phi[inner], 2 * between, rtol=1e-6)  # a disk above, one below
    area = ROWS.size * COLUMNS * math.pi / 4
    assert (p["solid_fraction"] * 0.5 * COLUMNS).sum() == pytest.approx(area, rel=1e-9)
    assert np.allclose(p.loc[rows, "number_density_err"], 0.0)


def test_velocity_and_drag_profiles_are_exact_and_integrate_to_q_star(tmp_path):
    sc, result = lattice(tmp_path, vx=lambda y: 40.0 * y, fdx=lambda y: 1e-3 + 0 * y,
                         fdy=lambda y: 2e-4 + 0 * y)
    a = analyze(result, t_from=0.0)
    p = a.profiles
    rows = p["number_density"] > 0
    n = p.loc[rows, "number_density"]
    u_star = sc.shear_velocity
    assert np.allclose(p.loc[rows, "up_over_ustar"], 40.0 * p.loc[rows, "y_over_d"] * D / u_star,
                       rtol=1e-12)
    assert np.allclose(p.loc[rows, "fdx_mean"], 1e-3, rtol=1e-12)
    assert np.allclose(p.loc[rows, "fdy_density"], n * 2e-4)
    assert np.allclose(p.loc[rows, "fdx_std"], 0.0, atol=1e-9)
    # the paper's route to q*: the integral of n u_p over the depth is the flux
    area_flux = (n * p.loc[rows, "up_over_ustar"] * u_star * 0.5 * COLUMNS).sum()
    q_profile = math.pi / 6 * D**3 * area_flux / (sc.width * D) / q_scale(a.sample)
    assert q_profile == pytest.approx(a.transport["q_star"], rel=1e-9)
    above = p.loc[p["y_over_d"] > 1.0, "U_over_ustar"]
    assert np.all(above > 0) and np.all(np.diff(above) > 0)


def test_drag_spread_is_the_standard_deviation(tmp_path):
    sc = scene()
    t = times(0.5)
    sign = np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)[None, :]
    result = write_result(tmp_path / "r", sc, t, tracks(1, t.size, y=2.25 * D, fdx=3e-4 * sign,
                                                           fdy=0.0 * sign))
    p = analyze(result, t_from=0.0).profiles.set_index("y_over_d")
    mean = 3e-4 * sign.mean()
    assert p.loc[2.25, "fdx_std"] == pytest.approx(np.sqrt(9e-8 - mean**2), rel=1e-9)
