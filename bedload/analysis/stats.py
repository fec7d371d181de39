"""Statistical errors of time averages: block averaging with the block length chosen from
the data's autocorrelation, and the jackknife over blocks for any function of sums.

A saved frame of a sheared bed is correlated with the next ones, so the spread of the
frames says nothing about the error of their mean. The frames are grouped into blocks
much longer than the integrated autocorrelation time tau_int of the series (Sokal's
automatic window), so that block means are nearly independent; every estimate of the
analysis is a function of per-block sums (a count, a sum of velocities, ...), and its
error is the delete-one-block jackknife of that function. For a plain mean this is the
familiar standard error of the block means; for ratios (a mean velocity = sum of
velocities / count), standard deviations and thresholds it propagates the error without
a formula per quantity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SOKAL_WINDOW = 5.0  # 1: the sum of autocorrelations stops at the first lag M >= 5 tau(M)
BLOCK_PER_TAU = 10.0  # 1: a block spans 10 tau_int; the error is then ~5 % low at most
MIN_BLOCKS = 10  # blocks at least; a longer correlation than T / (10 * 10) caps the block


def integrated_time(series: np.ndarray) -> np.ndarray:
    """Integrated autocorrelation time tau_int = 1/2 + sum_k rho(k), in samples, of each
    column of `series` (samples along axis 0), with Sokal's automatic window (the sum
    stops at the first lag M with M >= SOKAL_WINDOW tau(M)). The variance of the mean of N
    samples is 2 tau_int var / N. A constant column has tau_int = 1/2."""
    x = np.asarray(series, dtype=float)
    x = x.reshape(len(x), -1)
    n = len(x)
    if n < 2:
        return np.full(x.shape[1], 0.5)
    scale = np.abs(x).max(axis=0)
    x = x - x.mean(axis=0)
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(x, n=size, axis=0)
    acov = np.fft.irfft(spectrum * np.conj(spectrum), n=size, axis=0)[:n]
    var = acov[0]
    flat = var <= n * (1e-12 * scale) ** 2 + 1e-300  # no variation beyond round-off
    rho = acov / np.where(flat, 1.0, var)
    tau = 0.5 + np.cumsum(rho[1:], axis=0)  # tau(M) for M = 1 .. n-1
    lags = np.arange(1, n)[:, None]
    stop = lags >= SOKAL_WINDOW * tau
    first = np.where(stop.any(axis=0), stop.argmax(axis=0), n - 2)
    out = tau[first, np.arange(x.shape[1])]
    return np.where(flat, 0.5, np.maximum(out, 0.5))


@dataclass(frozen=True)
class Blocks:
    """How the frames of a window are grouped: `n` blocks of about `length` frames.
    `tau_frames` is the largest integrated autocorrelation time of the series the length
    was chosen from; `limited` is true where MIN_BLOCKS forced shorter blocks than
    BLOCK_PER_TAU tau_int (the errors are then lower bounds)."""

    n_frames: int
    length: int
    n: int
    tau_frames: float
    limited: bool
    frame_s: float

    @property
    def seconds(self) -> float:
        return self.length * self.frame_s

    def index(self) -> np.ndarray:
        """Block of each frame: nearly equal blocks covering every frame."""
        return (np.arange(self.n_frames) * self.n) // self.n_frames

    def record(self) -> dict:
        return dict(block_s=self.seconds, block_frames=self.length, n_blocks=self.n,
                    tau_int_s=self.tau_frames * self.frame_s, block_limited=self.limited)


def choose_blocks(n_frames: int, frame_s: float, *series) -> Blocks:
    """Blocks for a window of n_frames frames, from the autocorrelation of the given
    per-frame series (each samples x columns; columns that never vary are ignored)."""
    taus = [integrated_time(s) for s in series if np.size(s)]
    tau = max((float(t.max()) for t in taus if t.size), default=0.5)
    if n_frames < 2:
        return Blocks(n_frames, max(n_frames, 1), 1, tau, True, frame_s)
    wanted = max(1, math.ceil(BLOCK_PER_TAU * tau))
    most = max(1, n_frames // MIN_BLOCKS)
    length = min(wanted, most)
    n = max(2, n_frames // length)
    return Blocks(n_frames, n_frames // n, n, tau, wanted > most, frame_s)


def block_sums(values: np.ndarray, blocks: Blocks) -> np.ndarray:
    """Per-block sums of a per-frame array (frames along axis 0)."""
    values = np.asarray(values, dtype=float)
    out = np.zeros((blocks.n, *values.shape[1:]))
    np.add.at(out, blocks.index(), values)
    return out


def jackknife(func, sums: dict, *args):
    """Estimate and error of func(totals, *args), where totals maps each name of `sums`
    (arrays of per-block sums, blocks along axis 0) to its sum over all blocks. The
    error is the delete-one-block jackknife. An entry gets a NaN error where some
    leave-one-out value is not finite: then one block holds all of that entry's data
    (a bin high above the bed that one hop reached), the other leave-one-out values are
    the estimate itself, and their spread of zero (or round-off) is no error. Returns
    (estimate, error) as arrays of func's shape."""
    total = {k: v.sum(axis=0) for k, v in sums.items()}
    estimate = np.asarray(func(total, *args), dtype=float)
    n = next(iter(sums.values())).shape[0]
    if n < 2:
        return estimate, np.full(estimate.shape, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        loo = np.stack([np.asarray(func({k: total[k] - v[b] for k, v in sums.items()}, *args),
                                   dtype=float) for b in range(n)])
    good = np.isfinite(loo)
    count = good.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(good, loo, 0.0).sum(axis=0) / count
        dev2 = np.where(good, (loo - mean) ** 2, 0.0).sum(axis=0)
        error = np.sqrt((count - 1) / count * dev2)
    return estimate, np.where(count == n, error, np.nan)


def jackknife_table(func, sums: dict, *args) -> dict:
    """jackknife for a func that returns {name: array}: {name: (estimate, error)}."""
    names = []

    def stacked(total, *a):
        columns = func(total, *a)
        names[:] = list(columns)
        return np.stack([np.asarray(v, dtype=float) for v in columns.values()])

    estimate, error = jackknife(stacked, sums, *args)
    return {k: (estimate[m], error[m]) for m, k in enumerate(names)}


def ratio(num, den):
    """num / den, NaN where den is 0."""
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
