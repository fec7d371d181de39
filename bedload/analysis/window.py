"""The time window an analysis averages over.

Every paper case starts from a bed at rest, so the first part of the sheared run is the
bed spinning up: with the shipped scenes, q* over 1-2 s is 60 % of its value after 4 s
at tau* = 0.25, and within its errors of it at tau* = 0.5 and 1.5 (docs/analysis.md).
Averages start after SPIN_UP_S, or after SPIN_UP_FRACTION of the run where the run is
shorter than twice that, and end at the last saved frame; transport.json's `drift_z`
tells whether the window is steady.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import AnalysisError
from ..results import Result

SPIN_UP_S = 2.0  # s of sheared flow left out of every average by default
SPIN_UP_FRACTION = 0.5  # 1: the share of a short run left out instead


@dataclass(frozen=True)
class Window:
    """Frames with t_from <= t <= t_to (s, t = 0 at the start of the sheared run)."""

    t_from: float
    t_to: float

    @property
    def duration(self) -> float:
        return self.t_to - self.t_from

    def record(self) -> dict:
        return dict(t_from=self.t_from, t_to=self.t_to)


def default_start(run_end: float) -> float:
    """The spin-up left out of a sheared run that ends at run_end (s)."""
    return min(SPIN_UP_S, SPIN_UP_FRACTION * run_end)


def window(result: Result, t_from: float | None = None, t_to: float | None = None) -> Window:
    """The window of `result` from t_from (default: after the spin-up) to t_to (default:
    the last saved frame); it must hold at least two sheared frames."""
    times = np.unique(result.frames["t"].to_numpy()) if len(result.frames) else np.array([])
    sheared = times[times >= 0.0]
    if sheared.size < 2:
        raise AnalysisError(f"{result.dir} holds {sheared.size} frame(s) of sheared flow "
                            f"(t >= 0); an average needs two at least")
    end = float(sheared[-1])
    start = default_start(end) if t_from is None else float(t_from)
    stop = end if t_to is None else min(float(t_to), end)
    inside = sheared[(sheared >= start - 1e-12) & (sheared <= stop + 1e-12)]
    if inside.size < 2:
        raise AnalysisError(f"the window t = {start:g} .. {stop:g} s holds {inside.size} "
                            f"saved frame(s) of {result.dir} (sheared frames: t = 0 .. "
                            f"{end:g} s); choose --from below {end:g}")
    return Window(float(inside[0]), float(inside[-1]))
