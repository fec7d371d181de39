"""Every claim of reference/claims.csv can fail: each gets a constructed bed on which it
holds and one, differing in the one feature the claim reads, on which it must not.

The beds are per-bin sums of a time window (what bedload.analysis.pipeline accumulates)
built from profiles in y/d, split into two batches that differ by a percent so that every
quantity has an error; they go through the real column functions, the real
`quantities.measure` and `claims.evaluate`. A claim classed "built into the model" keeps
that verdict on both beds, and its measured verdict follows the bed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from bedload.analysis import claims, formulas, quantities
from bedload.analysis.modes import MODES, ModeRules
from bedload.analysis.pipeline import Analysis
from bedload.analysis.sampling import Grid
from bedload.analysis.stats import Batches
from bedload.constants import HEX_LAYER

GRID = Grid(-10.0, 0.5, 80)  # y/d -10 .. 30
LAYER = Grid.covering(GRID.lo - HEX_LAYER, GRID.edges[-1] + HEX_LAYER, HEX_LAYER / 8)
WIDTH = 5.0  # d
FRAMES = 1000
FRAME_S = 1e-3
PACKED = math.pi / (2 * math.sqrt(3))  # solid fraction of a hexagonal packing
JITTER = 0.01  # the two batches differ by this share of each sum, alternating by bin


@dataclass(frozen=True)
class Bed:
    """A window's profiles; every default is a bed on which the tau* = 1.5 claims hold."""
    shields: float = 1.5
    y_bed: float = -1.0  # n is the packed bed's below, falls above
    decay: float = 2.0  # d: e-folding height of n above y_bed
    concave_down: bool = False  # n falls as a downward parabola instead
    bump: float = 0.0  # height of a local peak of n at y/d = 2, 1/d^2
    y_move: float = -4.0  # u_p is zero below
    up_top: float = 8.0  # u_p/u* far above y_move
    creep: float = 1.0  # u_p below y_bed scaled by this (a packed bed all but at rest)
    y_loose: float = -3.0  # the layer-averaged solid fraction falls from here ...
    y_surface: float = 2.0  # ... to zero here
    deep_gradient: float = 0.0  # 1/d: relative change of the deep bed's solid fraction
    y_sheet: float = 0.0  # sheet flow gives way to saltation around here
    y_susp: float = 8.0  # saltation to suspension around here
    overlap: float = 1.5  # d: half-width of each change of mode
    no_suspension: bool = False
    fdx_0_10: float = 1e-3  # N: mean horizontal drag in 0 < y/d < 10
    fdx_below_0: float = -1e-3  # N: below y/d = 0
    fdx_above_10: float = 1e-3  # N: above y/d = 10
    fdy_share: float = 0.05  # |mean vertical drag| over the horizontal's scale
    fdy_signs: tuple = (1.0, -1.0, 1.0)  # below -1, in -1 .. 5, above 5
    y_fluctuation: float = 2.0  # the peak of the horizontal drag's standard deviation
    y_collision: float = -3.0  # the peak of the collision frequency
    collision_below: float = 4.5  # d from the peak down to 5 % of it
    collision_above: float = 14.0  # d from the peak up to 5 % of it
    free_path_slope: float = 0.2  # 1/d: of ln(free path)
    exchanges: int = 5  # in the window
    snapshot_top: float = 25.0  # y/d: the highest grain of a typical frame
    q_star: float = 10.0
    q_star_err: float = 0.1
    method: str = "kernel"  # where the collisions came from


def _ramp(y, at, half):
    """1 below at - half, 0 above at + half, linear between."""
    return np.clip((at + half - y) / (2 * half), 0.0, 1.0)


def profiles(b: Bed) -> dict:
    y = GRID.centres
    above = np.maximum(y - b.y_bed, 0.0)
    n = 1.15 * np.exp(-above / b.decay)
    if b.concave_down:  # below a tenth of its maximum n ends in a downward parabola
        tail = np.maximum(above - b.decay * np.log(10.0), 0.0)
        n = np.where(tail > 0, 0.115 * np.clip(1.0 - (tail / 3.0) ** 2, 0.0, 1.0), n)
    n = n + b.bump * np.exp(-((y - 2.0) / 0.75) ** 2)
    up = np.where(y > b.y_move, b.up_top * (1.0 - np.exp(-(y - b.y_move) / 3.0)), 0.0)
    up = np.where(y < b.y_bed, b.creep * up, up)
    sheet = _ramp(y, b.y_sheet, b.overlap)
    susp = 0.0 * y if b.no_suspension else (1.0 - _ramp(y, b.y_susp, b.overlap)) * (1 - sheet)
    p = dict(sheetflow=sheet, suspension=susp, saltation=1.0 - sheet - susp,
             transition=0.0 * y)
    fdx = np.where(y < 0, b.fdx_below_0, np.where(y < 10, b.fdx_0_10, b.fdx_above_10))
    scale = b.fdy_share * abs(b.fdx_0_10)
    fdy = scale * np.where(y < -1, b.fdy_signs[0], np.where(y < 5, b.fdy_signs[1],
                                                              b.fdy_signs[2]))
    std = 1e-3 * np.exp(-((y - b.y_fluctuation) / 2.0) ** 2)
    width = np.where(y < b.y_collision, b.collision_below, b.collision_above)
    freq = 100.0 * np.exp(-np.log(20.0) * ((y - b.y_collision) / width) ** 2)
    return dict(n=n, up=up, p=p, fdx=fdx, fdy=fdy, std=std, freq=freq,
                path=np.exp(b.free_path_slope * y))


def layer_phi(b: Bed) -> np.ndarray:
    y = LAYER.centres
    phi = PACKED * np.clip((b.y_surface - y) / (b.y_surface - b.y_loose), 0.0, 1.0)
    return phi * np.where(y < -5.0, 1.0 + b.deep_gradient * (y + 5.0), 1.0)


def window_sums(b: Bed) -> dict:
    """Per-bin totals of the window (what the pipeline sums over its frames)."""
    pr = profiles(b)
    count = pr["n"] * WIDTH * GRID.step * FRAMES
    moving = count * pr["up"]
    sums = dict(frames=np.array([float(FRAMES)]), count=count, area=count * 0.785,
                vx=pr["up"] * count, fdx=pr["fdx"] * count, fdy=pr["fdy"] * count,
                fdx2=(pr["fdx"] ** 2 + pr["std"] ** 2) * count,
                fdy2=(pr["fdy"] ** 2 + pr["std"] ** 2) * count, steps=count,
                starts=pr["freq"] * count * FRAME_S, rest=count - moving,
                area_layer=layer_phi(b) * FRAMES * WIDTH * LAYER.step,
                top_above=np.array(float(FRAMES if b.snapshot_top > 20 else 0)),
                exchanges=np.array(float(b.exchanges)))
    sums["path"] = pr["path"] * sums["starts"]
    for mode in MODES:
        sums[f"len_{mode}"] = moving * pr["p"][mode]
    sums["len_rest"] = 0.0 * count
    return sums


def analysis_of(b: Bed) -> Analysis:
    """An Analysis standing on the constructed sums: two batches that differ by JITTER."""
    a = object.__new__(Analysis)
    a.rules = ModeRules()
    tops = b.snapshot_top + np.linspace(-2.0, 2.0, FRAMES)
    a.sample = SimpleNamespace(grid=GRID, width_d=WIDTH, u_star=1.0, frame_s=FRAME_S,
                               fixed_top=GRID.lo, Y=np.vstack([tops, tops - 5.0]),
                               scene=SimpleNamespace(fluid=SimpleNamespace(shields=b.shields)))
    a.y_zero = 1.0 / 30.0
    y = GRID.centres
    a.fluid_U = np.where(y > a.y_zero, 2.5 * np.log(np.maximum(30.0 * y, 1.0)), 0.0)
    a.layer_grid = LAYER
    a.batches = Batches(FRAMES, FRAMES // 2, 2, 0.5, False, FRAME_S)
    a.transport = dict(q_star=b.q_star, q_star_err=b.q_star_err)
    a.collision_method = b.method
    a.sums = {}
    for k, total in window_sums(b).items():
        total = np.asarray(total, dtype=float)
        sign = (-1.0) ** np.arange(total.size).reshape(total.shape) if total.ndim else 1.0
        shake = 0.0 if k == "frames" else JITTER
        a.sums[k] = np.stack([total * (1 + shake * sign) / 2, total * (1 - shake * sign) / 2])
    return a


def judge(claim_id: str, beds: dict) -> pd.Series:
    """The claim's row of claims.csv judged on beds {tau*: Bed}."""
    measured = pd.concat([quantities.measure(analysis_of(replace(b, shields=tau)))
                          for tau, b in beds.items()], ignore_index=True)
    row = claims.evaluate(measured, TABLE[TABLE["id"] == claim_id])
    assert len(row) == 1, f"{claim_id} was not judged on {sorted(beds)}"
    return row.iloc[0]


TABLE = claims.table()
B = Bed()
CASES = (0.05, 0.25, 0.5, 1.5, 3.0)


def along(**values):
    """Beds of every paper case with the listed fields taking these values in turn."""
    return {tau: replace(B, **{k: v[i] for k, v in values.items()})
            for i, tau in enumerate(CASES)}


def at(tau, **changes):
    return {tau: replace(B, **changes)}


def both(taus, **changes):
    return {tau: replace(B, **changes) for tau in taus}


# claim -> (a bed on which it holds, a bed on which it must not), each {tau*: Bed}
COUNTERFACTUALS = {
    "fig2_loose_width_005": (at(0.05, y_loose=-1.0, y_surface=2.0),
                             at(0.05, y_loose=-8.0, y_surface=6.0)),
    "fig2_loose_bottom_025": (at(0.25, y_loose=-5.0, y_surface=1.0),
                              at(0.25, y_loose=-1.5, y_surface=1.0)),
    "fig2_moving_layer_025": (at(0.25, y_move=-2.0), at(0.25, y_move=-2.0, decay=0.5)),
    "fig2_moving_layer_trend": (along(y_move=[0.0, -1.0, -2.0, -3.0, -4.0]),
                                along(y_move=[0.0, -1.0, -3.0, -2.0, -4.0])),
    "fig2_saltation_above_20d_300": (at(3.0, snapshot_top=24.0), at(3.0, snapshot_top=12.0)),
    "fig2_loose_bottom_trend": (along(y_loose=[-1.0, -2.0, -3.0, -4.0, -5.0]),
                                along(y_loose=[-1.0, -2.0, -3.0, -2.0, -5.0])),
    "fig3_depth_scale_motion": (both((1.5, 3.0), snapshot_top=22.0),
                                both((1.5, 3.0), snapshot_top=15.0)),
    "fig3_suspension_exists": (both((1.5, 3.0)), both((1.5, 3.0), no_suspension=True)),
    "fig3_saltation_025": (at(0.25), at(0.25, y_sheet=30.0)),
    "fig3_exchange_005": (at(0.05, exchanges=3), at(0.05, exchanges=0)),
    "fig5_constant_below_m5": (along(), along(deep_gradient=[0, 0, 0, 0.1, 0])),
    "fig5_peak_300": (at(3.0, bump=0.3), at(3.0)),
    "fig5_upper_concave": (both((1.5, 3.0)), both((1.5, 3.0), concave_down=True)),
    "fig6_nonzero_below_origin": (along(), along(y_move=[0.5, -1.0, -2.0, -3.0, -4.0])),
    "fig6_nonzero_depth_005": (at(0.05, y_move=-2.0), at(0.05, y_move=-5.0)),
    "fig6_nonzero_depth_trend": ({0.05: replace(B, y_move=-2.0), 0.25: replace(B, y_move=-5.0)},
                                 {0.05: replace(B, y_move=-5.0), 0.25: replace(B, y_move=-2.0)}),
    "fig6_nonzero_depth_025": (at(0.25, y_move=-5.0), at(0.25, y_move=-1.0)),
    "fig6_slip_trend": (along(up_top=[2.0, 4.0, 6.0, 8.0, 10.0]),
                        along(up_top=[2.0, 4.0, 8.0, 6.0, 10.0])),
    "fig7_suspension_whole_trend": (along(y_susp=[14.0, 12.0, 10.0, 8.0, 6.0], decay=[4] * 5),
                                    along(y_susp=[14.0, 12.0, 8.0, 10.0, 6.0], decay=[4] * 5)),
    "fig7_suspension_pure_trend": (along(y_susp=[14.0, 12.0, 10.0, 8.0, 6.0], decay=[4] * 5),
                                   along(y_susp=[14.0, 12.0, 8.0, 10.0, 6.0], decay=[4] * 5)),
    "fig7_sheet_whole_trend": (along(y_sheet=[-2.0, -1.0, 0.0, 1.0, 2.0]),
                               along(y_sheet=[-2.0, 0.0, -1.0, 1.0, 2.0])),
    "fig7_sheet_pure_trend": (along(y_sheet=[-2.0, -1.0, 0.0, 1.0, 2.0]),
                              along(y_sheet=[-2.0, 0.0, -1.0, 1.0, 2.0])),
    "fig7_saltation_whole_trend": (along(y_sheet=[-1.0, -1.5, -2.0, -2.5, -3.0], y_move=[-6] * 5),
                                   along(y_sheet=[-1.0, -1.5, -2.0, -1.0, -3.0], y_move=[-6] * 5)),
    "fig7_saltation_pure_trend": (along(y_sheet=[0, -1.0, 0.0, 1.0, 2.0],
                                        y_susp=[0, 9.0, 8.0, 7.0, 6.0]),
                                  along(y_sheet=[0, -1.0, 0.0, -1.0, 2.0],
                                        y_susp=[0, 9.0, 8.0, 9.0, 6.0])),
    "fig9_fdx_small_above_10": (at(1.5), at(1.5, fdx_above_10=100.0)),
    "fig9_saltation_predominant_0_10": (at(1.5), at(1.5, y_sheet=9.0, y_susp=20.0)),
    "fig9_fdx_accelerates_0_10": (at(1.5), at(1.5, fdx_0_10=-1e-3)),
    "fig9_fdx_decelerates_below_0": (at(1.5), at(1.5, fdx_below_0=1e-3)),
    "fig9_vertical_under_10pc": (at(1.5), at(1.5, fdy_share=0.5)),
    "fig9_fdy_down_m1_5": (at(1.5), at(1.5, fdy_signs=(1.0, 1.0, 1.0))),
    "fig9_fdy_up_above_5": (at(1.5), at(1.5, fdy_signs=(1.0, -1.0, -1.0))),
    "fig9_fdy_up_below_m1": (at(1.5), at(1.5, fdy_signs=(-1.0, -1.0, 1.0))),
    "fig10_fluctuation_peak": (at(1.5), at(1.5, y_fluctuation=9.0)),
    "fig11_peak": (at(1.5), at(1.5, y_collision=3.0)),
    "fig11_peak_in_pure_sheet": (at(1.5, y_sheet=1.0), at(1.5, y_sheet=-3.0)),
    "fig11_zero_below": (at(1.5), at(1.5, collision_below=1.5)),
    "fig11_zero_above": (at(1.5), at(1.5, collision_above=6.0)),
    "fig11_saltation_to_suspension": (at(1.5, y_susp=11.0), at(1.5, y_susp=6.0)),
    "fig11_free_path_grows": (at(1.5), at(1.5, free_path_slope=-0.2)),
    "fig11_suspension_begins_5": (at(1.5, y_susp=6.5), at(1.5, y_susp=9.5)),
    "concl4_saltation_suspension": (both((1.5, 3.0)), both((1.5, 3.0), no_suspension=True)),
    "concl4_saltation_sheet": (both((1.5, 3.0)), both((1.5, 3.0), overlap=0.1)),
}


def _formula_beds(formula_id):
    """q* set against one formula: a bed case by case that holds each Fig. 8 reading of
    it, and one that does not."""
    f = {tau: float(formulas.evaluate(tau)[formula_id].iloc[0]) for tau in CASES}
    over = {0.05: 2.0 * f[0.05] + 0.1, 0.25: 1.9 * f[0.25], 0.5: 1.4 * f[0.5],
            1.5: 0.8 * f[1.5], 3.0: 0.6 * f[3.0]}
    beds = {tau: replace(B, q_star=q, q_star_err=1e-3 * q) for tau, q in over.items()}
    flipped = {tau: replace(b, q_star=f[tau] ** 2 / b.q_star if f[tau] > 0 else 0.0,
                            q_star_err=1e-3 * b.q_star) for tau, b in beds.items()}
    far = {tau: replace(b, q_star=5.0 * f[tau] + 1.0) for tau, b in beds.items()}
    return dict(agreement=(beds, far), over_at_small=(beds, flipped),
                under_at_large=(beds, flipped), trend=(beds, flipped))


for _f in formulas.table()["id"]:
    for _reading, _pair in _formula_beds(_f).items():
        COUNTERFACTUALS[f"fig8_{_reading}_{_f}"] = _pair


def test_every_claim_has_a_counterfactual():
    assert set(COUNTERFACTUALS) == set(claims.table()["id"])


@pytest.mark.parametrize("claim_id", sorted(COUNTERFACTUALS))
def test_the_claim_holds_on_one_bed_and_not_on_its_counterfactual(claim_id):
    holds, fails = COUNTERFACTUALS[claim_id]
    good, bad = judge(claim_id, holds), judge(claim_id, fails)
    assert good["measured_verdict"] == "holds", good.to_dict()
    assert bad["measured_verdict"] == "does not hold", bad.to_dict()
    built_in = bool(good["built_in"])
    expected = claims.BUILT_IN if built_in else None
    assert good["verdict"] == (expected or "holds")
    assert bad["verdict"] == (expected or "does not hold")


def test_only_what_the_model_fixes_is_built_into_it():
    table = claims.table().fillna({"built_in": ""})
    assert set(table.loc[table["built_in"] != "", "id"]) == {"fig6_nonzero_below_origin"}


def test_an_exact_zero_is_no_edge_read_off_the_bins():
    """Nothing moves below the origin: the depth is 0 with no error, and "greater than 0"
    does not hold (bin quantisation added to the zero, the mutant, gives "undecided")."""
    m = quantities.measure(analysis_of(replace(B, y_move=0.5)))
    depth = m.set_index("quantity").loc["nonzero_velocity_depth"]
    assert depth["value"] == 0.0 and depth["err"] == 0.0


def test_fig11_from_frames_is_undecided_and_says_why():
    """A result whose collisions come from the contacts of its saved frames (the
    engines) cannot decide a Fig. 11 claim, however clear its profile; the peak at the
    fixed row with sheet flow all around it, from a packed bed's ringing, does not pass
    on any result."""
    for claim_id in ("fig11_peak", "fig11_zero_below", "fig11_zero_above",
                     "fig11_free_path_grows", "fig11_peak_in_pure_sheet"):
        holds = {tau: replace(b, method="contacts")
                 for tau, b in COUNTERFACTUALS[claim_id][0].items()}
        row = judge(claim_id, holds)
        assert row["measured_verdict"] == "holds" and row["verdict"] == "undecided"
        assert "no contact starts between frames" in row["note"]
    ringing = at(1.5, y_collision=-9.75, y_sheet=5.0, y_move=-8.0, method="contacts")
    assert judge("fig11_peak_in_pure_sheet", ringing)["verdict"] != "holds"
    # with the peak in the bed, where almost nothing moves, the sheet-flow share is no
    # measurement, even from the kernel's starts
    still = at(1.5, y_collision=-9.75, y_sheet=5.0, y_move=-10.0, creep=1e-5)
    assert judge("fig11_peak_in_pure_sheet", still)["verdict"] == "not measured"


def test_exchanges_and_snapshots_from_grain_tracks(tmp_path):
    """From tracks: grain 0 hops on the surface (y/d 1.5), sinks to y/d = -0.3 and stops
    for 0.3 s: one exchange; grain 1 does the same but stops on the surface (y/d 0.2);
    grain 2 stops below it for 0.05 s only, grain 3 never rises above the surface layer.
    Grain 4 flies at y/d = 25 in 30 % of the frames, at 2 otherwise: the typical
    snapshot's highest grain is at 2 (the window's highest, the mutant, at 25)."""
    from bedload.analysis import analyze
    from support.synthetic import D, scene, times, tracks, write_result
    t = times(1.0)
    n = t.size
    y = np.zeros((5, n))
    vx = np.full((5, n), 0.2)
    for g, (stop_y, rest) in enumerate([(-0.3, 0.3), (0.2, 0.3), (-0.3, 0.05), (-0.3, 0.3)]):
        y[g] = np.where(t < 0.4, 1.5 if g != 3 else 0.3, stop_y)
        vx[g, (t >= 0.4) & (t < 0.4 + rest)] = 0.0
    y[4] = np.where(np.arange(n) % 10 < 3, 25.0, 2.0)
    x = np.cumsum(vx, axis=1) * (t[1] - t[0])
    result = write_result(tmp_path / "r", scene(), t,
                          tracks(5, n, y=y * D, vx=vx, x_unwrapped=x,
                                 touched=np.ones((5, n), bool)))
    m = analyze(result, t_from=0.0).measurements.set_index("quantity")
    assert m.loc["exchange_rate", "value"] == pytest.approx(1.0 / 1.0, rel=0.01)
    assert m.loc["snapshots_above_20d", "value"] == pytest.approx(0.3, abs=0.01)
    assert m.loc["snapshot_top_median", "value"] == 2.0
    assert m.loc["max_height", "value"] == 25.0
