"""Sediment transport rate (the paper's Fig. 8), by two independent methods.

q* = q / sqrt((s - 1) g d^3), q the grain volume carried per unit time through a unit
width of channel; the 2-D domain is W wide and one diameter deep.

- Flux: q = (A3 d^3 / (W d)) sum_i u_pi, averaged over the frames of the window (the
  paper's integral of number density times particle velocity over the depth is the same
  sum, binned).
- Seam crossings: the net number of grains whose unwrapped x passes a multiple of W (the
  periodic seam) during the window, N, gives q = N A3 d^3 / (d T). It counts whole grains
  and uses positions only, not velocities.

The two agree within their errors for any correct result; their errors come from the
same batches (bedload.analysis.stats), whose length follows the slower of the two series.
q* of the window's first and second halves, and their difference in combined errors
(`drift_z`), show a window that has not reached a steady state: the stationarity test
passes (`stationary`) where |drift_z| <= DRIFT_LIMIT. Each half's error comes from its
own five or more batches (a t-distribution of four degrees of freedom or more), so a
steady window fails the test about once in 25 windows at most. The halves' errors are
corrected for short batches (bedload.analysis.stats) with the autocorrelation time of
the flux less its straight-line fit: a drift itself looks like a long correlation, and
would otherwise inflate the errors that are to detect it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..constants import A3
from .sampling import Sample
from .stats import batch_sums, choose_batches, integrated_time, jackknife, ratio

DRIFT_LIMIT = 3.0  # combined errors: a larger difference of the halves is a drift


def q_scale(sample: Sample) -> float:
    """sqrt((s - 1) g d^3): the q of q* = 1 (m^2/s); NaN without gravity or fluid."""
    scene = sample.scene
    g = scene.run.gravity
    s = scene.specific_gravity if scene.fluid_on else math.nan
    return math.sqrt((s - 1.0) * g * sample.d**3) if g > 0 and s > 1 else math.nan


def flux_series(sample: Sample) -> np.ndarray:
    """q* of each frame from the grains' streamwise velocities."""
    d = sample.d
    return A3 * d**3 * sample.VX.sum(axis=0) / (sample.width_d * d * d) / q_scale(sample)


def crossing_series(sample: Sample) -> np.ndarray:
    """Net number of seam crossings in each step (frame k-1 -> k; none at frame 0)."""
    image = np.floor(sample.X / sample.width_d)
    out = np.zeros(sample.n_frames)
    out[1:] = np.diff(image, axis=1).sum(axis=0)
    return out


def _detrended(series: np.ndarray) -> np.ndarray:
    k = np.arange(series.size, dtype=float)
    if series.size < 3:
        return series - series.mean()
    return series - np.polyval(np.polyfit(k, series, 1), k)


def transport(sample: Sample) -> dict:
    """transport.json's record: q* by both methods with their errors, the window and the
    batches."""
    flux = flux_series(sample)
    crossings = crossing_series(sample)
    batches = choose_batches(sample.n_frames, sample.frame_s, flux, crossings)
    steps = np.ones(sample.n_frames)
    steps[0] = 0.0
    sums = dict(flux=batch_sums(flux, batches), frames=batch_sums(np.ones_like(flux), batches),
                crossings=batch_sums(crossings, batches), steps=batch_sums(steps, batches))
    per_crossing = A3 * sample.d**2 / sample.frame_s / q_scale(sample)
    mean = lambda s: ratio(s["flux"], s["frames"])  # noqa: E731
    grow = batches.inflation
    q, q_err = jackknife(mean, sums, inflation=grow)
    qc, qc_err = jackknife(lambda s: per_crossing * ratio(s["crossings"], s["steps"]), sums,
                           inflation=grow)
    # a window that is not yet stationary shows as a difference of its two halves
    half = batches.n // 2
    steady_grow = replace(batches, tau_frames=float(max(
        integrated_time(_detrended(flux))[0], integrated_time(_detrended(crossings))[0]))
                          ).inflation
    (q1, e1), (q2, e2) = (jackknife(mean, {k: v[part] for k, v in sums.items()},
                                    inflation=steady_grow)
                          for part in (slice(0, half), slice(half, None)))
    combined = float(np.hypot(e1, e2))
    drift = (q2 - q1) / combined if combined > 0 else np.nan
    stationary = bool(abs(drift) <= DRIFT_LIMIT) if combined > 0 else bool(q1 == q2)
    return dict(q_star=float(q), q_star_err=float(q_err), q_star_crossings=float(qc),
                q_star_crossings_err=float(qc_err), crossings=int(crossings.sum()),
                q_star_first_half=float(q1), q_star_first_half_err=float(e1),
                q_star_second_half=float(q2), q_star_second_half_err=float(e2),
                drift_z=float(drift), stationary=stationary, drift_limit=DRIFT_LIMIT,
                shields=sample.scene.fluid.shields,
                **sample.window.record(), n_frames=sample.n_frames, **batches.record())
