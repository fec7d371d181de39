"""Statistical errors of time averages: batch averaging with the batch length chosen from
the data's autocorrelation, and the jackknife over batches for any function of sums.

A saved frame of a sheared bed is correlated with the next ones, so the spread of the
frames says nothing about the error of their mean. The frames are grouped into batches
much longer than the integrated autocorrelation time tau_int of the series (Sokal's
automatic window), so that batch means are nearly independent; every estimate of the
analysis is a function of per-batch sums (a count, a sum of velocities, ...), and its
error is the delete-one-batch jackknife of that function. For a plain mean this is the
familiar standard error of the batch means; for ratios (a mean velocity = sum of
velocities / count), standard deviations and thresholds it propagates the error without
a formula per quantity.

The batch rule: batches span BATCH_PER_TAU tau_int where the window holds MIN_BATCHES of
them; otherwise the window is cut into MIN_BATCHES batches (a jackknife over fewer batches
has an error of its own of 1/sqrt(2 (n - 1)), a third at five). Batch means of a series
correlated over tau_int spread less than independent ones would: for an exponential
autocorrelation their variance is R = 1 - x (1 - exp(-1/x)) times the one an
independent batch would have, x = tau_int / batch length, so every batch error is
multiplied by 1/sqrt(R) (`Batches.inflation`: 1.05 at ten tau_int, 1.65 at one). On AR(1)
series whose window allows batches of two tau_int only, the corrected error is 0.94 of the
exact error of the mean, the uncorrected one 0.74 (rms over 100 series:
`pytest -s tests/unit/test_analysis_stats.py -k shorter`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SOKAL_WINDOW = 5.0  # 1: the sum of autocorrelations stops at the first lag M >= 5 tau(M)
BATCH_PER_TAU = 10.0  # 1: a batch spans 10 tau_int where the window allows it
MIN_BATCHES = 10  # batches at least; a longer correlation than T / (10 * 10) caps the batch
#                  (and `Batches.inflation` corrects the error for the shorter batch)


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
class Batches:
    """How the frames of a window are grouped: `n` batches of about `length` frames.
    `tau_frames` is the largest integrated autocorrelation time of the series the length
    was chosen from; `limited` is true where MIN_BATCHES forced shorter batches than
    BATCH_PER_TAU tau_int (the errors then rest on `inflation` more than by 5 %)."""

    n_frames: int
    length: int
    n: int
    tau_frames: float
    limited: bool
    frame_s: float

    @property
    def seconds(self) -> float:
        return self.length * self.frame_s

    @property
    def inflation(self) -> float:
        """1/sqrt(R): the factor by which the spread of batch means of a series with an
        exponential autocorrelation over tau_frames understates the error of the mean."""
        x = self.tau_frames / max(self.length, 1)
        return 1.0 / math.sqrt(1.0 - x * -math.expm1(-1.0 / x)) if x > 0 else 1.0

    def index(self) -> np.ndarray:
        """Batch of each frame: nearly equal batches covering every frame."""
        return (np.arange(self.n_frames) * self.n) // self.n_frames

    def record(self) -> dict:
        return dict(block_s=self.seconds, block_frames=self.length, n_blocks=self.n,
                    tau_int_s=self.tau_frames * self.frame_s, block_limited=self.limited,
                    block_inflation=self.inflation)


def choose_batches(n_frames: int, frame_s: float, *series) -> Batches:
    """Batches for a window of n_frames frames, from the autocorrelation of the given
    per-frame series (each samples x columns; columns that never vary are ignored)."""
    taus = [integrated_time(s) for s in series if np.size(s)]
    tau = max((float(t.max()) for t in taus if t.size), default=0.5)
    if n_frames < 2:
        return Batches(n_frames, max(n_frames, 1), 1, tau, True, frame_s)
    wanted = max(1, math.ceil(BATCH_PER_TAU * tau))
    most = max(1, n_frames // MIN_BATCHES)
    length = min(wanted, most)
    n = max(2, n_frames // length)
    return Batches(n_frames, n_frames // n, n, tau, wanted > most, frame_s)


def batch_sums(values: np.ndarray, batches: Batches) -> np.ndarray:
    """Per-batch sums of a per-frame array (frames along axis 0)."""
    values = np.asarray(values, dtype=float)
    out = np.zeros((batches.n, *values.shape[1:]))
    np.add.at(out, batches.index(), values)
    return out


def jackknife(func, sums: dict, *args, inflation: float = 1.0):
    """Estimate and error of func(totals, *args), where totals maps each name of `sums`
    (arrays of per-batch sums, batches along axis 0) to its sum over all batches. The
    error is the delete-one-batch jackknife. An entry gets a NaN error where some
    leave-one-out value is not finite: then one batch holds all of that entry's data
    (a bin high above the bed that one hop reached), the other leave-one-out values are
    the estimate itself, and their spread of zero (or round-off) is no error. The error
    is multiplied by `inflation` (the batches' Batches.inflation). Returns (estimate,
    error) as arrays of func's shape."""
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
    return estimate, np.where(count == n, inflation * error, np.nan)


def jackknife_table(func, sums: dict, *args, inflation: float = 1.0) -> dict:
    """jackknife for a func that returns {name: array}: {name: (estimate, error)}."""
    names = []

    def stacked(total, *a):
        columns = func(total, *a)
        names[:] = list(columns)
        return np.stack([np.asarray(v, dtype=float) for v in columns.values()])

    estimate, error = jackknife(stacked, sums, *args, inflation=inflation)
    return {k: (estimate[m], error[m]) for m, k in enumerate(names)}


def seed_mean(values, errors):
    """(mean, error, sd) over independent seeds: the error is the larger of the runs'
    errors propagated, sqrt(sum err^2) / n, and the seeds' spread over sqrt(n) (the
    runs' errors alone where one seed has a value, the spread alone where a run has no
    error); sd is the seeds' sample standard deviation. Seeds without a value are left
    out."""
    v = np.asarray(values, dtype=float)
    e = np.asarray(errors, dtype=float)
    ok = np.isfinite(v)
    n = int(ok.sum())
    if not n:
        return math.nan, math.nan, math.nan
    sd = float(np.std(v[ok], ddof=1)) if n > 1 else math.nan
    spread = sd / math.sqrt(n) if n > 1 else math.nan
    runs = float(np.sqrt((e[ok] ** 2).sum()) / n) if np.isfinite(e[ok]).all() else math.nan
    known = [x for x in (runs, spread) if math.isfinite(x)]
    return float(v[ok].mean()), (max(known) if known else math.nan), sd


def ratio(num, den):
    """num / den, NaN where den is 0."""
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
