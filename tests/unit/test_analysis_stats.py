"""Batch averaging: the autocorrelation time and the error of a mean of a correlated
series against the exact values of an AR(1) process, and its fall as 1/sqrt(T)."""

import numpy as np
import pytest

from bedload.analysis.stats import (BATCH_PER_TAU, batch_sums, choose_batches,
                                    integrated_time, jackknife, ratio)

PHI = 0.9  # x_k = PHI x_{k-1} + noise: tau_int = (1 + PHI) / (2 (1 - PHI)) = 9.5 samples


def ar1(n, rng, phi=PHI):
    noise = rng.standard_normal(n)
    x = np.empty(n)
    x[0] = noise[0] / np.sqrt(1 - phi**2)
    for k in range(1, n):  # the series itself, not the analysis: a loop is fine here
        x[k] = phi * x[k - 1] + noise[k]
    return x


def mean_error(x):
    batches = choose_batches(x.size, 1.0, x)
    sums = dict(x=batch_sums(x, batches), n=batch_sums(np.ones_like(x), batches))
    return jackknife(lambda s: ratio(s["x"], s["n"]), sums)[1], batches


def test_integrated_time_of_ar1():
    rng = np.random.default_rng(1)
    taus = [float(integrated_time(ar1(40000, rng))[0]) for _ in range(5)]
    assert np.mean(taus) == pytest.approx((1 + PHI) / (2 * (1 - PHI)), rel=0.08)
    assert integrated_time(np.full(100, 3.0))[0] == 0.5


def test_batch_error_is_the_exact_error_and_falls_as_one_over_root_t():
    rng = np.random.default_rng(2)
    variance = 1.0 / (1 - PHI**2)
    short, long = [], []
    for _ in range(8):
        err, batches = mean_error(ar1(20000, rng))
        assert batches.length >= BATCH_PER_TAU * 8 and not batches.limited
        short.append(float(err))
        long.append(float(mean_error(ar1(80000, rng))[0]))
    exact = np.sqrt(variance * 2 * 9.5 / 20000)  # var of the mean: 2 tau_int var / N
    assert np.mean(short) == pytest.approx(exact, rel=0.15)
    assert np.mean(short) / np.mean(long) == pytest.approx(2.0, rel=0.15)


def test_few_frames_cap_the_batch_length():
    batches = choose_batches(50, 1e-3, ar1(50, np.random.default_rng(3)))
    assert batches.n >= 10 and batches.limited


def test_jackknife_of_a_ratio_matches_the_delta_method():
    rng = np.random.default_rng(4)
    num, den = rng.normal(10, 1, (40, 3)), rng.normal(5, 0.5, (40, 3))
    est, err = jackknife(lambda s: ratio(s["a"], s["b"]), dict(a=num, b=den))
    r = num.sum(0) / den.sum(0)
    delta = np.sqrt(((num - r * den) ** 2).sum(0) * 40 / 39) / den.sum(0)
    assert np.allclose(est, r) and np.allclose(err, delta, rtol=0.1)


def test_an_entry_one_batch_holds_has_no_error():
    """A bin that grains reached in one batch only: its leave-one-out values are the
    estimate itself (or undefined), so its error is NaN, not zero; a bin reached in two
    batches has a finite error."""
    rng = np.random.default_rng(5)
    num = np.zeros((10, 3))
    den = np.zeros((10, 3))
    num[4, 0], den[4, 0] = 15.0 * 3, 3.0  # one hop, three frames, in batch 4
    num[[2, 7], 1], den[[2, 7], 1] = [10.0, 30.0], [1.0, 2.0]
    num[:, 2], den[:, 2] = rng.normal(5.0, 1.0, 10), 1.0
    est, err = jackknife(lambda s: ratio(s["a"], s["b"]), dict(a=num, b=den))
    assert est[0] == 15.0 and np.isnan(err[0])
    assert est[1] == 40.0 / 3.0 and np.isfinite(err[1]) and err[1] > 1.0
    assert np.isfinite(err[2]) and 0.1 < err[2] < 1.0


def exact_error_of_mean(n, phi=PHI):
    """The exact standard error of the mean of n samples of a stationary AR(1) series."""
    k = np.arange(1, n)
    return np.sqrt((1 + 2 * np.sum((1 - k / n) * phi**k)) / (n * (1 - phi**2)))


def test_batches_shorter_than_the_correlation_are_corrected():
    """phi = 0.99 (tau_int = 99.5 samples) in 2000 samples: the ten batches are two tau_int
    long, and their spread is a quarter below the exact error of the mean; the correction
    for short batches brings it within 12 % (the error without it, the mutant, fails the
    first assert)."""
    rng = np.random.default_rng(6)
    corrected, plain, grown = [], [], []
    for _ in range(100):
        x = ar1(2000, rng, phi=0.99)
        batches = choose_batches(x.size, 1.0, x)
        sums = dict(x=batch_sums(x, batches), n=batch_sums(np.ones_like(x), batches))
        mean = lambda s: ratio(s["x"], s["n"])  # noqa: E731
        assert batches.limited
        grown.append(batches.inflation)
        corrected.append(float(jackknife(mean, sums, inflation=batches.inflation)[1]))
        plain.append(float(jackknife(mean, sums)[1]))
    exact = exact_error_of_mean(2000, 0.99)
    rms = [np.sqrt(np.mean(np.square(e))) / exact for e in (corrected, plain)]
    print(f"\n[short batches] rms error / exact: corrected {rms[0]:.3f}, plain {rms[1]:.3f}, "
          f"mean inflation {np.mean(grown):.3f}")
    assert rms[0] == pytest.approx(1.0, abs=0.12)
    assert rms[1] < 0.8
    assert np.mean(grown) > 1.15
    assert choose_batches(20000, 1.0, ar1(20000, rng)).inflation == pytest.approx(1.05, abs=0.01)
