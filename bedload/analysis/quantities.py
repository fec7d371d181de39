"""The quantities the paper's claims are about (bedload.analysis.claims judges them):
each registered by `quantity` with its unit, and its docstring as its definition, and
measured on an analysis by `measure`.

Every quantity is a function of the analysis' per-batch sums, so its error is the
jackknife over batches; an elevation read off the bins adds the bin's quantisation
(step / sqrt(12)) in quadrature, except a thickness that is exactly zero because no bin
met its condition in any batch (no edge was read).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd

from . import formulas
from .modes import MODES
from .stats import jackknife, ratio

LOOSE_FRACTION = 0.9  # the loose structure begins where the layer-averaged solid
#                       fraction falls below this share of the packed bed's
SURFACE_FRACTION = 0.1  # ... and ends where it falls below this share
MOVING_UP = 0.1  # u_p/u*: the smallest mean grain velocity counted as non-zero
PRESENT = 0.01  # bins with n below this share of its maximum hold too few grains
ZERO_FREQUENCY = 0.05  # a collision frequency below this share of its peak is zero
UPPER_EDGE = 0.1  # n below this share of its maximum is the profile's upper edge
LAYER_WINDOW = 8  # fine bins per hexagonal layer spacing (bedload.constants.HEX_LAYER)
SNAPSHOT_TOP = 20.0  # y/d: half the paper's water depth (h = 20 cm = 40 d)
EXCHANGE_REST_S = 0.1  # s: a grain stopped rests this long at least
EXCHANGE_FROM = 0.5  # y/d: a moving grain above this (on the surface) before it stops
NO_STARTS = ("no contact starts between frames in this result (collisions from '{method}': "
             "the contacts at saved frames, a lower bound that misses most impacts and "
             "counts a packed bed's ringing); Fig. 11 needs the starts counted at every step")


@dataclass(frozen=True)
class Quantity:
    name: str
    unit: str
    definition: str
    func: object
    elevation: bool | str = False  # read off the bins ("layer": the layer-spacing grid)
    direct: bool = False  # measured from the analysis itself, not from batch sums
    exact_zero: bool = False  # a thickness: 0 means no bin met the condition
    starts: bool = False  # needs the contact starts of every step (Fig. 11)


QUANTITIES: dict = {}


def quantity(unit: str, elevation: bool | str = False, direct: bool = False,
             exact_zero: bool = False, starts: bool = False):
    """Register a measurement named after its function; its docstring defines it."""
    def register(func):
        QUANTITIES[func.__name__] = Quantity(func.__name__, unit, " ".join(func.__doc__.split()),
                                             func, elevation, direct, exact_zero, starts)
        return func
    return register


# -- helpers on the columns of one evaluation (bins of the profile grid) -----------------
def _first(mask, start, step):
    """First index from start (inclusive) in direction step where mask holds, or None."""
    k = start
    while 0 <= k < mask.size:
        if mask[k]:
            return k
        k += step
    return None


def _present(c):
    n = c["number_density"]
    top = np.nanmax(n) if np.isfinite(n).any() else np.nan
    return np.isfinite(n) & (n >= PRESENT * top)


def _peak(values, where):
    masked = np.where(where & np.isfinite(values), values, -np.inf)
    k = int(np.argmax(masked))
    return k if np.isfinite(masked[k]) else None


def _layer_phi(c, a):
    """Solid fraction averaged over one hexagonal layer spacing, and the lower edge of
    each window: a packed bed shows no layering in it."""
    g = a.layer_grid
    phi = ratio(c["area_layer"], c["frames"]) / (a.sample.width_d * g.step)
    kernel = np.ones(LAYER_WINDOW) / LAYER_WINDOW
    return np.convolve(phi, kernel, "valid"), g.edges[:g.n - LAYER_WINDOW + 1]


def _window_centre(a, k):
    return float(a.layer_grid.edges[k] + 0.5 * LAYER_WINDOW * a.layer_grid.step)


def _region(a, lo, hi):
    y = a.sample.grid.centres
    return (y > lo) & (y < hi)


def _region_mean(c, a, axis, lo, hi):
    sel = _region(a, lo, hi)
    return float(ratio(c[axis][sel].sum(), c["count"][sel].sum()))


# -- Fig. 2, 5: the loose structure and the number density ---------------------------------
def _loose_edge(c, a, fraction):
    """Going up from the densest layer, the centre of the first window one layer spacing
    tall whose solid fraction is below `fraction` of the densest window's."""
    phi, _ = _layer_phi(c, a)
    top = int(np.nanargmax(phi))
    k = _first(phi < fraction * phi[top], top, 1)
    return np.nan if k is None else _window_centre(a, k)


@quantity("y/d", elevation="layer")
def loose_bottom(c, a):
    """Bottom of the loose structure: where the solid fraction averaged over one layer
    spacing falls below LOOSE_FRACTION of the densest layer's."""
    return _loose_edge(c, a, LOOSE_FRACTION)


@quantity("y/d", elevation="layer")
def loose_top(c, a):
    """Top of the loose structure: where it falls below SURFACE_FRACTION of it."""
    return _loose_edge(c, a, SURFACE_FRACTION)


@quantity("d", elevation="layer")
def loose_thickness(c, a):
    """Width of the loose structure: loose_top - loose_bottom."""
    return loose_top(c, a) - loose_bottom(c, a)


@quantity("1")
def deep_density_spread(c, a):
    """Spread (max - min over mean) of the layer-averaged solid fraction over the windows
    between the top of the fixed row and y/d = -5: a constant number density gives 0."""
    phi, lower = _layer_phi(c, a)
    upper = lower + LAYER_WINDOW * a.layer_grid.step
    sel = (lower >= a.sample.fixed_top) & (upper <= -5.0) & np.isfinite(phi)
    if sel.sum() < 2:
        return np.nan
    return float((phi[sel].max() - phi[sel].min()) / phi[sel].mean())


@quantity("1/d^2")
def n_peak_prominence(c, a):
    """Height of the highest local maximum of n above the zero-velocity level of the flow
    over the lowest n between that level and it (0 for a profile that only falls)."""
    sel = (a.sample.grid.centres > a.y_zero) & np.isfinite(c["number_density"])
    n = c["number_density"][sel]
    if n.size < 2:
        return np.nan
    return float((n - np.minimum.accumulate(n)).max())


@quantity("errors", direct=True)
def n_peak_significance(a, measured):
    """n_peak_prominence over its error (0 for no peak, with no error)."""
    value, err = measured["n_peak_prominence"]
    if not err > 0:
        return (0.0 if value == 0 else np.nan), (0.0 if value == 0 else np.nan)
    return value / err, np.nan


@quantity("1/d^2")
def n_top_curvature(c, a):
    """Curvature d2n/dy2 over the mean n of a parabola fitted to n(y) in the bins above the
    flow's zero level where n lies between PRESENT and UPPER_EDGE of its maximum (the
    upper edge of the profile); positive is upward concave."""
    n = c["number_density"]
    top = np.nanmax(n)
    y = a.sample.grid.centres
    sel = (y > a.y_zero) & np.isfinite(n) & (n >= PRESENT * top) & (n < UPPER_EDGE * top)
    if sel.sum() < 3:
        return np.nan
    coef = np.polyfit(y[sel], n[sel], 2)
    return float(2.0 * coef[0] / n[sel].mean())


@quantity("d", exact_zero=True)
def moving_layer_thickness(c, a):
    """Height of the moving layer: from the bottom edge of the lowest to the top edge of the
    highest bin with u_p/u* >= MOVING_UP holding at least PRESENT of the densest bin's n."""
    k = np.flatnonzero(_present(c) & (c["up_over_ustar"] >= MOVING_UP))
    if not k.size:
        return 0.0
    edges = a.sample.grid.edges
    return float(edges[k[-1] + 1] - edges[k[0]])


@quantity("y/d", elevation=True, direct=True)
def max_height(a, measured):
    """Highest centre elevation of a loose grain in the window (an extreme value that
    grows with the window: no error, and no claim reads it)."""
    return float(a.sample.Y.max()), np.nan


def snapshot_sums(sample, batches) -> dict:
    """Per batch: the frames whose highest loose grain centre is above SNAPSHOT_TOP."""
    from .stats import batch_sums
    return dict(top_above=batch_sums(sample.Y.max(axis=0) > SNAPSHOT_TOP, batches))


@quantity("y/d", direct=True)
def snapshot_top_median(a, measured):
    """Median over the window's frames of the highest loose grain centre in the frame
    (the snapshot statistic of Fig. 2); its error is the spread of the batches' medians
    over sqrt(batches)."""
    top = a.sample.Y.max(axis=0)
    index = a.batches.index()
    per_batch = np.array([np.median(top[index == b]) for b in range(a.batches.n)])
    err = per_batch.std(ddof=1) / math.sqrt(per_batch.size) if per_batch.size > 1 else np.nan
    return float(np.median(top)), float(err * a.batches.inflation)


@quantity("1")
def snapshots_above_20d(c, a):
    """Share of the window's frames (snapshots) whose highest loose grain centre is above
    y/d = SNAPSHOT_TOP, half the water depth."""
    return float(ratio(c["top_above"], c["frames"].sum()))


# -- Fig. 6: particle velocity ---------------------------------------------------------
@quantity("d", elevation=True, exact_zero=True)
def nonzero_velocity_depth(c, a):
    """Thickness of the layer below the zero-velocity level of the flow (y = k_s/30) in
    which u_p/u* >= MOVING_UP, counted downward from that level through adjacent bins."""
    y = a.sample.grid.centres
    below = np.flatnonzero(y < a.y_zero)
    if not below.size:
        return np.nan
    moving = np.nan_to_num(c["up_over_ustar"], nan=-np.inf) >= MOVING_UP
    k = below[-1]
    if not moving[k]:
        return 0.0
    last = _first(~moving, k, -1)
    lowest = 0 if last is None else last + 1
    return float(a.y_zero - a.sample.grid.edges[lowest])


@quantity("u*")
def slip_above_origin(c, a):
    """Grain-weighted mean of (U - u_p)/u* over the bins above y/d = 0."""
    sel = (a.sample.grid.centres > 0) & (c["count"] > 0)
    count = c["count"][sel].sum()
    u_star = a.sample.u_star
    if not (count > 0 and u_star > 0):
        return np.nan
    return float(((c["count"] * a.fluid_U)[sel].sum() - c["vx"][sel].sum() / u_star) / count)


# -- Figs. 4, 7: moving modes and layers -----------------------------------------------
def _layer(name):
    def measure(c, a):
        return float(c[name])
    measure.__name__ = name
    measure.__doc__ = (f"{name.split('_')[0].capitalize()} layer ({name.split('_')[1]}) "
                       f"thickness, bedload.analysis.modes.layer_columns.")
    return measure


for _mode in ("suspension", "transition", "saltation", "sheetflow"):
    for _layer_name in ("whole", "pure"):
        quantity("d", elevation=True, exact_zero=True)(
            _layer(f"{_mode}_{_layer_name}_thickness"))


@quantity("1")
def share_suspension(c, a):
    """Share of suspension in the moving trajectory length of the window."""
    return float(c["share_suspension"])


@quantity("1")
def share_saltation(c, a):
    """Share of saltation in the moving trajectory length of the window."""
    return float(c["share_saltation"])


def exchange_sums(sample, trajectories, batches) -> dict:
    """Per batch: the exchanges (`exchange_rate`) that begin in it, counted at the frame
    the grain stops."""
    from .modes import RESTING
    from .stats import batch_sums
    rest_frames = max(1, int(round(EXCHANGE_REST_S / sample.frame_s)))
    mode = trajectories.step_mode
    events = np.zeros(sample.n_frames)
    for g in range(sample.n_grains):  # a loop over grains (tens), not frames
        resting = mode[g] == RESTING
        moving = (mode[g] >= 0) & ~resting
        edges = np.diff(np.concatenate([[0], resting.astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        last_rest_end = 0
        for k0, k1 in zip(starts, ends):
            long_enough = k1 - k0 >= rest_frames
            came_moving = k0 > 0 and moving[k0 - 1]
            if long_enough and came_moving and sample.Y[g, k0] < 0.0 and \
                    sample.Y[g, last_rest_end:k0].max() >= EXCHANGE_FROM:
                events[k0] += 1.0
            last_rest_end = k1
    return dict(exchanges=batch_sums(events, batches))


@quantity("1/s")
def exchange_rate(c, a):
    """Exchanges between moving and bed grains per second (Fig. 3): a grain that moved
    with its centre above y/d = EXCHANGE_FROM (on the surface) stops (rests, slower than
    the mode rules' rest speed, for EXCHANGE_REST_S at least) with its centre below the
    initial sand surface (y/d = 0, the surface layer's mean centre after packing)."""
    return float(ratio(c["exchanges"].sum(), c["frames"].sum() * a.sample.frame_s))


@quantity("1")
def saltation_share_0_10(c, a):
    """Share of saltation in the moving trajectory length within 0 < y/d < 10."""
    sel = _region(a, 0.0, 10.0)
    moving = sum(c[f"len_{m}"][sel].sum() for m in MODES)
    return float(ratio(c["len_saltation"][sel].sum(), moving))


@quantity("y/d", elevation=True)
def suspension_bottom(c, a):
    """Bottom edge of the whole suspension layer."""
    return float(c["suspension_whole_bottom"])


@quantity("d", elevation=True, exact_zero=True)
def coexist_saltation_suspension(c, a):
    """Thickness of the bins where saltation and suspension both exist."""
    return float(c["coexist_saltation_suspension"])


@quantity("d", elevation=True, exact_zero=True)
def coexist_saltation_sheetflow(c, a):
    """Thickness of the bins where saltation and sheet flow both exist."""
    return float(c["coexist_saltation_sheetflow"])


@quantity("y/d", elevation=True)
def saltation_to_suspension_y(c, a):
    """Going up from the bin where saltation is most probable, the first bin centre where
    suspension is at least as probable."""
    k = _peak(c["p_saltation"], np.isfinite(c["p_saltation"]))
    if k is None:
        return np.nan
    found = _first(np.nan_to_num(c["p_suspension"], nan=-1.0) >= c["p_saltation"], k, 1)
    return np.nan if found is None else float(a.sample.grid.centres[found])


# -- Fig. 8: transport rate -----------------------------------------------------------
@lru_cache(maxsize=64)
def _formulas_at(shields: float) -> dict:
    return {k: float(v) for k, v in formulas.evaluate(shields).iloc[0].items()}


def _formula_quantities(formula_id, name):
    def over(a, measured):
        reference = _formulas_at(float(a.sample.scene.fluid.shields))[formula_id]
        if not reference > 0:
            return np.nan, np.nan
        return a.transport["q_star"] / reference, a.transport["q_star_err"] / reference

    def minus(a, measured):
        reference = _formulas_at(float(a.sample.scene.fluid.shields))[formula_id]
        return a.transport["q_star"] - reference, a.transport["q_star_err"]

    over.__name__, minus.__name__ = f"q_star_over_{formula_id}", f"q_star_minus_{formula_id}"
    over.__doc__ = f"q* (flux) over the formula of {name} at the case's tau*."
    minus.__doc__ = f"q* (flux) minus the formula of {name} at the case's tau*."
    quantity("1", direct=True)(over)
    quantity("1", direct=True)(minus)


for _formula in formulas.table().itertuples():
    _formula_quantities(_formula.id, _formula.name)


# -- Figs. 9, 10: drag -----------------------------------------------------------------
@quantity("1")
def fdx_density_share_above_10(c, a):
    """Largest |mean horizontal drag per unit area| above y/d = 10 over the largest
    anywhere."""
    f = np.abs(c["fdx_density"])
    if not np.isfinite(f).any():
        return np.nan
    above = _region(a, 10.0, np.inf) & np.isfinite(f)
    return float(f[above].max() / np.nanmax(f)) if above.any() else 0.0


@quantity("1")
def fdy_over_fdx(c, a):
    """Largest |mean vertical drag per unit area| over the largest |horizontal|."""
    fx, fy = np.abs(c["fdx_density"]), np.abs(c["fdy_density"])
    if not np.isfinite(fx).any():
        return np.nan
    return float(np.nanmax(fy) / np.nanmax(fx))


def _drag_mean(axis, lo, hi, name, where):
    def measure(c, a):
        return _region_mean(c, a, axis, lo, hi) if axis in c else np.nan
    measure.__name__ = name
    measure.__doc__ = (f"Mean {'horizontal' if axis == 'fdx' else 'vertical'} drag on the "
                       f"grains {where}, N.")
    return measure


for _args in (("fdx", 0.0, 10.0, "fdx_mean_0_10", "in 0 < y/d < 10"),
              ("fdx", -np.inf, 0.0, "fdx_mean_below_0", "below y/d = 0"),
              ("fdy", -1.0, 5.0, "fdy_mean_m1_5", "in -1 < y/d < 5"),
              ("fdy", 5.0, np.inf, "fdy_mean_above_5", "above y/d = 5"),
              ("fdy", -np.inf, -1.0, "fdy_mean_below_m1", "below y/d = -1")):
    quantity("N")(_drag_mean(*_args))


@quantity("y/d", elevation=True)
def fdx_std_peak_y(c, a):
    """Bin centre of the largest standard deviation of the horizontal drag on a grain,
    among bins holding at least PRESENT of the densest bin's n."""
    k = _peak(c["fdx_std"], _present(c))
    return np.nan if k is None else float(a.sample.grid.centres[k])


# -- Fig. 11: collisions ---------------------------------------------------------------
def _collision_peak(c):
    return _peak(c["collision_frequency"], _present(c))


@quantity("y/d", elevation=True, starts=True)
def collision_peak_y(c, a):
    """Bin centre of the largest collision frequency, among bins holding at least PRESENT
    of the densest bin's n."""
    k = _collision_peak(c)
    return np.nan if k is None else float(a.sample.grid.centres[k])


def _collision_zero(c, a, step):
    k = _collision_peak(c)
    if k is None:
        return np.nan
    f = c["collision_frequency"]
    zero = np.nan_to_num(f, nan=0.0) < ZERO_FREQUENCY * f[k]
    found = _first(zero, k, step)
    return np.nan if found is None else float(a.sample.grid.centres[found])


@quantity("y/d", elevation=True, starts=True)
def collision_zero_below(c, a):
    """Going down from the peak, the first bin centre where the collision frequency is
    below ZERO_FREQUENCY of the peak's."""
    return _collision_zero(c, a, -1)


@quantity("y/d", elevation=True, starts=True)
def collision_zero_above(c, a):
    """Going up from the peak, the first bin centre where the collision frequency is below
    ZERO_FREQUENCY of the peak's (a bin no grain reaches counts as zero)."""
    return _collision_zero(c, a, 1)


@quantity("1", starts=True)
def p_sheetflow_at_collision_peak(c, a):
    """Existence probability of sheet flow in the bin of the collision-frequency peak;
    undefined where that bin holds less than the mode rules' min_share of all moving
    trajectory length (a probability of almost no motion, as at the fixed row)."""
    k = _collision_peak(c)
    if k is None:
        return np.nan
    moving = sum(c[f"len_{m}"] for m in MODES)
    if not moving[k] >= a.rules.min_share * moving.sum() > 0:
        return np.nan
    return float(c["p_sheetflow"][k])


@quantity("1/d", starts=True)
def free_path_log_slope_above_5(c, a):
    """Slope of ln(free path) against y/d fitted over the bins above y/d = 5."""
    lam = c["free_path_over_d"]
    sel = _region(a, 5.0, np.inf) & np.isfinite(lam) & (lam > 0)
    if sel.sum() < 3:
        return np.nan
    return float(np.polyfit(a.sample.grid.centres[sel], np.log(lam[sel]), 1)[0])


# -- measuring ---------------------------------------------------------------------------
def measure(analysis) -> pd.DataFrame:
    """Every quantity on one analysis: quantity, case (tau*), value, err, unit."""
    names = [k for k, q in QUANTITIES.items() if not q.direct]

    def all_quantities(totals):
        columns = analysis.columns(totals)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.array([_safe(QUANTITIES[k].func, columns, analysis) for k in names])

    est, err = jackknife(all_quantities, analysis.sums, inflation=analysis.batches.inflation)
    measured = {}
    for k, v, e in zip(names, est, err):
        q = QUANTITIES[k]
        grid = dict(layer=analysis.layer_grid).get(q.elevation, analysis.sample.grid)
        if q.elevation and not (q.exact_zero and v == 0.0 and e == 0.0):
            e = math.hypot(e, grid.step / math.sqrt(12.0))
        measured[k] = (float(v), float(e))
    for k, q in QUANTITIES.items():
        if q.direct:
            measured[k] = tuple(float(x) for x in q.func(analysis, measured))
    case = analysis.sample.scene.fluid.shields
    method = analysis.collision_method
    no_starts = NO_STARTS.format(method=method) if method != "kernel" else ""
    return pd.DataFrame([dict(quantity=k, case=case, value=v, err=e, unit=QUANTITIES[k].unit,
                              note=no_starts if QUANTITIES[k].starts else "")
                         for k, (v, e) in measured.items()])


def _safe(func, columns, analysis):
    try:
        return func(columns, analysis)
    except (ValueError, IndexError, KeyError, np.linalg.LinAlgError):
        return np.nan  # the quantity is undefined on this profile (e.g. nothing moves)
