"""The frames of a time window as arrays, and their sums per frame and elevation bin.

This is the "prepare" step every analysis shares. The loose grains of the window become
(grain, frame) arrays — elevations and streamwise positions in d from the flow origin,
velocities in m/s, fluid forces in N — so that trajectories are rows and frames columns,
and every per-frame quantity is one `np.bincount` over (frame, bin), never a loop over
frames. The fixed row is left out of every analysis: it does not move.

Bins are `step` d tall on a grid anchored at y/d = 0, so the bins of two results line up
and can be compared bin by bin (bedload.analysis.compare).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import AnalysisError
from ..results import Result
from .window import Window

BIN_WIDTH = 0.5  # d: height of a profile bin


@dataclass(frozen=True)
class Grid:
    """Bins [lo + k step, lo + (k+1) step), k = 0 .. n-1, in d."""

    lo: float
    step: float
    n: int

    @classmethod
    def covering(cls, y_min: float, y_max: float, step: float) -> "Grid":
        k0 = math.floor(y_min / step)
        k1 = math.floor(y_max / step) + 1
        return cls(k0 * step, step, max(1, k1 - k0))

    @property
    def edges(self) -> np.ndarray:
        return self.lo + self.step * np.arange(self.n + 1)

    @property
    def centres(self) -> np.ndarray:
        return self.lo + self.step * (np.arange(self.n) + 0.5)

    def of(self, y) -> np.ndarray:
        return np.clip(np.floor((np.asarray(y) - self.lo) / self.step).astype(np.int64),
                       0, self.n - 1)


class Sample:
    """The loose grains of `window` in `result`, as (grain, frame) arrays.

    Y, X: centre elevation and unwrapped streamwise position, d (y from the flow origin);
    VX, VY: velocity, m/s; FDX, FDY: fluid force, N (None without fluid); TOUCHED: a
    contact since the previous frame; NCONTACT: contacts at the frame; COLLISIONS:
    contacts begun since the previous frame (None where the result does not count them).
    `t` holds the frame times, `frame_s` the interval between frames."""

    def __init__(self, result: Result, window: Window, bin_width: float = BIN_WIDTH):
        scene = result.scene
        self.scene = scene
        self.window = window
        self.d = scene.particles.diameter
        self.width_d = scene.width / self.d
        self.u_star = scene.shear_velocity if scene.fluid_on else 0.0
        f = result.frames
        fixed = f["fixed"].to_numpy()
        fixed_y = f["y"].to_numpy()[fixed]
        self.fixed_top = float(fixed_y.max() / self.d + 0.5) if fixed_y.size else -math.inf
        t_all = f["t"].to_numpy()
        inside = (t_all >= window.t_from - 1e-12) & (t_all <= window.t_to + 1e-12) & ~fixed
        g = f[inside]
        t = g["t"].to_numpy()
        ids = g["id"].to_numpy()
        order = np.lexsort((t, ids))
        self.t = np.unique(t)
        self.ids = np.unique(ids)
        ng, nf = self.ids.size, self.t.size
        if ng * nf != len(g) or not np.array_equal(t[order].reshape(ng, nf)[0], self.t):
            raise AnalysisError(f"{result.dir}: the frames of t = {window.t_from:g} .. "
                                f"{window.t_to:g} s do not all hold the same loose grains")
        self.frame_s = float(np.median(np.diff(self.t)))

        def grid_of(name, scale=1.0):
            return g[name].to_numpy()[order].reshape(ng, nf) / scale

        self.Y = grid_of("y", self.d)
        self.X = grid_of("x_unwrapped", self.d)
        self.VX, self.VY = grid_of("vx"), grid_of("vy")
        self.TOUCHED = grid_of("touched").astype(bool)
        self.NCONTACT = grid_of("ncontact")
        self.FDX = grid_of("fdx") if "fdx" in g else None
        self.FDY = grid_of("fdy") if "fdy" in g else None
        self.COLLISIONS = grid_of("collisions") if "collisions" in g else None
        self.grid = Grid.covering(float(self.Y.min()) - 0.5, float(self.Y.max()) + 0.5,
                                  bin_width)
        self.bins = self.grid.of(self.Y)
        # a step is the motion from frame k-1 to frame k; it counts at its midpoint
        self.step_bins = np.zeros_like(self.bins)
        self.step_bins[:, 1:] = self.grid.of(0.5 * (self.Y[:, 1:] + self.Y[:, :-1]))
        self.step_length = np.zeros_like(self.Y)
        self.step_length[:, 1:] = np.hypot(np.diff(self.X, axis=1), np.diff(self.Y, axis=1))

    @property
    def n_grains(self) -> int:
        return self.ids.size

    @property
    def n_frames(self) -> int:
        return self.t.size

    def sums(self, values=1.0, bins=None, grid: Grid | None = None, batches=None):
        """Sum of `values` (grain x frame, or a scalar) per bin and per frame — an array
        (frames, bins) — or, given `batches` (bedload.analysis.stats.Batches), per batch:
        (batches, bins)."""
        grid = grid or self.grid
        bins = self.bins if bins is None else bins
        rows = np.arange(self.n_frames) if batches is None else batches.index()
        n_rows = self.n_frames if batches is None else batches.n
        cell = rows[None, :] * grid.n + bins
        weights = np.broadcast_to(np.asarray(values, dtype=float), cell.shape)
        return np.bincount(cell.ravel(), weights=weights.ravel(),
                           minlength=n_rows * grid.n).reshape(n_rows, grid.n)

    def step_sums(self, values=1.0, batches=None):
        """As sums for steps: values[:, k] belongs to the step k-1 -> k and is binned at
        its midpoint; frame 0 of the window has no step and adds nothing."""
        values = np.broadcast_to(np.asarray(values, dtype=float), self.Y.shape).copy()
        values[:, 0] = 0.0
        return self.sums(values, self.step_bins, batches=batches)

    def area_sums(self, grid: Grid | None = None, batches=None):
        """Area (d^2) of the grains' disks in each bin, summed as `sums` does: each disk
        of diameter 1 is cut exactly by the bin edges, so a bin's solid area fraction
        needs no assumption about where in the bin a centre sits."""
        grid = grid or self.grid
        out = 0.0
        for part, k in disk_parts(self.Y, grid):
            out = out + self.sums(part, k, grid, batches)
        return out


def disk_parts(y, grid: Grid):
    """The exact areas (d^2) of disks of diameter 1 centred at elevations y (d) that fall
    in the bins of `grid`: pairs (area, bin) for each of the bins a disk can span, the
    areas 0 where a disk does not reach that far."""
    r = 0.5
    first = grid.of(y - r)
    for m in range(int(math.ceil(2 * r / grid.step)) + 1):  # the bins a disk can span
        k = first + m
        lo = np.clip(grid.lo + k * grid.step - y, -r, r)
        hi = np.clip(grid.lo + (k + 1) * grid.step - y, -r, r)
        yield np.where(k < grid.n, _below(hi, r) - _below(lo, r), 0.0), np.minimum(k, grid.n - 1)


def _below(z, r):
    """Area of a disk of radius r between its centre line and height z (|z| <= r, signed):
    the integral of the chord 2 sqrt(r^2 - s^2) from 0 to z."""
    root = np.sqrt(np.maximum(r * r - z * z, 0.0))
    return z * root + r * r * np.arcsin(np.clip(z / r, -1.0, 1.0))
