"""The time window an analysis averages over.

Every paper case starts from a bed at rest, so the first part of the sheared run is the
bed spinning up: with the shipped scenes, q* over 1-2 s is 60 % of its value after 4 s
at tau* = 0.25, and within its errors of it at tau* = 0.5 and 1.5 (docs/analysis.md).
By default averages start after SPIN_UP_S, or after SPIN_UP_FRACTION of the run where
the run is shorter than twice that, and end at the last saved frame.

`t_from = "spin-up"` (what `bedload sweep` uses) reads the end of the spin-up off the
run itself (`spin_up_end`): the running q* (the flux averaged over the RISE_WINDOW_S
before each frame) first reaches half of the mean flux of the run's second half at
t_half; the rest of the rise is given as long again, and SPIN_UP_MARGIN_S at least:
t_from = t_half + max(SPIN_UP_MARGIN_S, t_half), at most SPIN_UP_FRACTION of the run.
A bed that never reaches half its later flux (nothing moves) keeps the default start.
Whatever the rule, transport.json's stationarity test (`drift_z`, `stationary`) tells
whether the window it chose is steady.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import AnalysisError
from ..results import Result

SPIN_UP_S = 2.0  # s of sheared flow left out of every average by default
SPIN_UP_FRACTION = 0.5  # 1: the share of a short run left out instead, and the most
#                         the data's rule leaves out
RISE_WINDOW_S = 0.25  # s: the running q* of the data's rule averages over this
SPIN_UP_MARGIN_S = 1.0  # s: the least the data's rule adds after the half-rise
SPIN_UP = "spin-up"  # t_from asking for the data's rule
RULES = {
    "given": "t_from as asked",
    "default": f"t_from = min({SPIN_UP_S:g} s, {SPIN_UP_FRACTION:g} x the run)",
    "data": f"t_from = t_half + max({SPIN_UP_MARGIN_S:g} s, t_half), at most "
            f"{SPIN_UP_FRACTION:g} x the run; t_half: the first time the flux averaged "
            f"over the {RISE_WINDOW_S:g} s before reaches half the mean flux of the run's "
            f"second half",
}


@dataclass(frozen=True)
class Window:
    """Frames with t_from <= t <= t_to (s, t = 0 at the start of the sheared run); `rule`
    says how t_from was chosen (RULES), `t_half` the half-rise time of the data's
    rule."""

    t_from: float
    t_to: float
    rule: str = "given"
    t_half: float = math.nan

    @property
    def duration(self) -> float:
        return self.t_to - self.t_from

    def record(self) -> dict:
        return dict(t_from=self.t_from, t_to=self.t_to, window_rule=self.rule,
                    window_rule_text=RULES[self.rule], t_half=self.t_half)


def default_start(run_end: float) -> float:
    """The spin-up left out of a sheared run that ends at run_end (s)."""
    return min(SPIN_UP_S, SPIN_UP_FRACTION * run_end)


def flux_history(result: Result):
    """(t, sum of the loose grains' streamwise velocities) of every sheared frame."""
    f = result.frames
    f = f[(f["t"] >= 0.0) & ~f["fixed"].to_numpy(bool)]
    by_frame = f.groupby("t", sort=True)["vx"].sum()
    return by_frame.index.to_numpy(float), by_frame.to_numpy(float)


def spin_up_end(t: np.ndarray, flux: np.ndarray):
    """(t_from, t_half) of the data's rule (module docstring) on a flux history; t_half
    is NaN where the running flux never reaches half the later mean (t_from is then the
    default start)."""
    end = float(t[-1])
    latest = SPIN_UP_FRACTION * end
    later = flux[t >= 0.5 * end].mean() if (t >= 0.5 * end).any() else math.nan
    if not later > 0:
        return default_start(end), math.nan
    frame = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    width = max(1, int(round(RISE_WINDOW_S / frame)))
    csum = np.concatenate([[0.0], np.cumsum(flux)])
    k = np.arange(1, t.size + 1)
    running = (csum[k] - csum[np.maximum(k - width, 0)]) / np.minimum(k, width)
    reached = np.flatnonzero(running >= 0.5 * later)
    if not reached.size:
        return default_start(end), math.nan
    t_half = float(t[reached[0]])
    return min(t_half + max(SPIN_UP_MARGIN_S, t_half), latest), t_half


def window(result: Result, t_from: float | str | None = None,
           t_to: float | None = None) -> Window:
    """The window of `result` from t_from (default: after the spin-up; "spin-up": the
    data's rule) to t_to (default: the last saved frame); it must hold at least two
    sheared frames."""
    times = np.unique(result.frames["t"].to_numpy()) if len(result.frames) else np.array([])
    sheared = times[times >= 0.0]
    if sheared.size < 2:
        raise AnalysisError(f"{result.dir} holds {sheared.size} frame(s) of sheared flow "
                            f"(t >= 0); an average needs two at least")
    end = float(sheared[-1])
    t_half = math.nan
    if t_from is None:
        start, rule = default_start(end), "default"
    elif isinstance(t_from, str):
        if t_from != SPIN_UP:
            raise AnalysisError(f"--from {t_from}: a time in s or '{SPIN_UP}'")
        start, t_half = spin_up_end(*flux_history(result))
        rule = "data"
    else:
        start, rule = float(t_from), "given"
    stop = end if t_to is None else min(float(t_to), end)
    inside = sheared[(sheared >= start - 1e-12) & (sheared <= stop + 1e-12)]
    if inside.size < 2:
        raise AnalysisError(f"the window t = {start:g} .. {stop:g} s holds {inside.size} "
                            f"saved frame(s) of {result.dir} (sheared frames: t = 0 .. "
                            f"{end:g} s); choose --from below {end:g}")
    return Window(float(inside[0]), float(inside[-1]), rule, t_half)
