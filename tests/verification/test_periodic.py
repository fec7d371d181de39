"""Periodic streamwise boundary (docs/model.md, "Units, coordinates, time"): a collision across the seam is the
same collision in the interior, shifted in x, to round-off. The contact history (the
incremental springs) survives a grain wrapping round mid-contact."""

from __future__ import annotations

import math

import numpy as np
import pytest

from support.scenes import D, explicit_scene

W = 0.05  # m
DT = 1e-7


def run_shifted(run_scene, bodies, shift, **dotted):
    moved = [dict(b, x=(b["x"] + shift) % W) for b in bodies]
    scene = explicit_scene(moved, **{"domain.width": W, "time.dt": DT, "time.duration": 4e-5,
                                     "output.every": DT, **dotted})
    return run_scene(scene).frames.sort_values(["t", "id"]).reset_index(drop=True)


def pair_across_seam():
    """Grain 0 just left of the seam, grain 1 across it, touching along 30 deg; both
    drift downstream so grain 0's centre crosses the seam ~4 us into a ~10 us contact."""
    n = np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0))])
    c0 = np.array([W - 1e-6, 0.01])
    c1 = c0 + D * (1.0 + 2e-5) * n
    return [dict(x=c0[0], y=c0[1], vx=0.25, vy=0.1, omega=3.0),
            dict(x=c1[0], y=c1[1], vx=0.1, vy=-0.05)]


def grain_onto_fixed_at_seam():
    """A fixed grain straddling the seam, struck obliquely from upstream."""
    n = np.array([math.cos(math.radians(200.0)), math.sin(math.radians(200.0))])
    fixed = np.array([0.3 * D, 0.01])
    c = fixed + D * (1.0 + 2e-5) * n
    return [dict(x=fixed[0], y=fixed[1], fixed=True),
            dict(x=c[0] % W, y=c[1], vx=0.3, vy=0.05, omega=-2.0)]


@pytest.mark.parametrize("make", [pair_across_seam, grain_onto_fixed_at_seam],
                         ids=["free-pair", "onto-fixed"])
def test_collision_across_seam_equals_interior(run_scene, make):
    bodies = make()
    seam = run_shifted(run_scene, bodies, 0.0)
    inner = run_shifted(run_scene, bodies, -0.5 * W)  # the same bodies at mid-domain
    assert len(seam) == len(inner)
    moving = ~seam["fixed"].to_numpy()
    # the collision happened, and (free pair) grain 0 wrapped round during it
    held = seam["ncontact"].to_numpy() > 0
    assert held.sum() > 50
    if make is pair_across_seam:
        g0 = seam[seam["id"] == 0]
        crossed = g0["x"].to_numpy() < 0.5 * W
        assert crossed.any() and (~crossed).any()
        assert np.any(crossed & (g0["ncontact"].to_numpy() > 0))
        assert np.any(~crossed & (g0["ncontact"].to_numpy() > 0))
    assert np.all((seam["x"] >= 0) & (seam["x"] < W))
    # same contact history, step by step
    assert np.array_equal(seam["ncontact"].to_numpy(), inner["ncontact"].to_numpy())
    scale = {"vx": 0.3, "vy": 0.3, "omega": 3.0 / D}
    diffs = {}
    for col, s in scale.items():
        diffs[col] = float(np.abs(seam[col] - inner[col]).max())
        assert diffs[col] <= 1e-9 * s, col
    # displacements (unwrapped) and elevations agree to round-off in position
    for frame in (seam, inner):
        x0 = frame.groupby("id")["x_unwrapped"].transform("first")
        frame["dx"] = frame["x_unwrapped"] - x0
    diffs["dx"] = float(np.abs(seam["dx"] - inner["dx"])[moving].max())
    diffs["y"] = float(np.abs(seam["y"] - inner["y"]).max())
    print(f"\n[seam {make.__name__}] max |seam - interior|: "
          + ", ".join(f"{k} {v:.1e}" for k, v in diffs.items()))
    assert diffs["dx"] < 1e-13 and diffs["y"] < 1e-13
    # the collision did something
    end = seam[seam["t"] == seam["t"].max()]
    start = seam[seam["t"] == seam["t"].min()]
    assert np.abs(end["vx"].to_numpy() - start["vx"].to_numpy())[moving[:len(end)]].max() > 0.01


def test_unwrapped_x_is_continuous_across_the_seam(run_scene):
    scene = explicit_scene([dict(x=W - 0.002, y=0.01, vx=-0.5), dict(x=0.002, y=0.03, vx=0.5)],
                           **{"domain.width": W, "contact.kn": 1.0e3, "contact.ks": 1.0e3,
                              "time.dt": 1e-5, "time.duration": 0.25, "output.every": 1e-3})
    f = run_scene(scene).frames
    for pid, v in ((0, -0.5), (1, 0.5)):
        g = f[f["id"] == pid]
        # free flight: x_unwrapped = x0 + v t exactly linear, x its image in [0, W)
        assert np.allclose(g["x_unwrapped"], g["x_unwrapped"].iloc[0] + v * g["t"], atol=1e-12)
        assert np.allclose(np.mod(g["x_unwrapped"], W), g["x"], atol=1e-12)
        assert (g["x_unwrapped"].iloc[-1] - g["x_unwrapped"].iloc[0]) == pytest.approx(
            v * 0.25, rel=1e-12)
