"""The threshold of motion: where the model's q* against tau* rises above a stated small
reference rate, with its error; and the Shields curve it is compared with.

The model's threshold is a reference-rate threshold (as Parker's W* = 0.002 is for flume
data): tau*_c is the tau* at which q* reaches Q_REF, interpolated linearly in q*^(2/3) (in which
the excess-shear laws q* = a (tau* - tau*_c)^1.5 of Meyer-Peter & Mueller, Wong & Parker
and Fernandez Luque & van Beek are straight lines) between the two measured tau* that
bracket it, the lower one the last below Q_REF with every larger
tau* above it (so a single noisy point above the reference does not move the threshold
down). Its error is that of q*: the seed means are drawn DRAWS times from normal
distributions of their errors and the threshold found again in each draw; the spread of
those thresholds is the error. The bracket (the two tau* it lies between) says how far
the interpolation itself may be trusted.

Q_REF = 0.01 is about four grains crossing the periodic seam in a 4 s window on the
paper's bed (a crossing over 4 s is q* = pi d^2 / (24 s) / sqrt((s-1) g d^3) = 2.3e-3 for
its grains): small against the q* of tau* = 0.25 (about 2.7), and resolved by a few seeds.

The Shields curve is the fit of Soulsby & Whitehouse (1997), in the dimensionless grain
size D* = d ((s - 1) g / nu^2)^(1/3):

    tau*_c = 0.30 / (1 + 1.2 D*) + 0.055 (1 - exp(-0.020 D*))

(Soulsby, R. L. & Whitehouse, R. J. S. (1997), Threshold of sediment motion in coastal
environments, Proc. Pacific Coasts and Ports '97, Christchurch, 1, 149-154; also Soulsby,
R. L. (1997), Dynamics of Marine Sands, Thomas Telford, eq. 77). For the paper's grains
(d = 5 mm, s = 2.65, nu = 1e-6 m^2/s) D* = 126 and tau*_c = 0.053.
"""

from __future__ import annotations

import math

import numpy as np

Q_REF = 0.01  # q*: the reference rate whose crossing is the model's threshold
DRAWS = 4000  # draws of the seed means for the threshold's error


def d_star(diameter: float, relative_density: float, gravity: float, nu: float) -> float:
    """The dimensionless grain size D* = d ((s - 1) g / nu^2)^(1/3)."""
    return diameter * ((relative_density - 1.0) * gravity / nu**2) ** (1.0 / 3.0)


def shields_curve(dstar: float) -> float:
    """tau*_c of the Soulsby & Whitehouse (1997) fit of the Shields curve at D*."""
    return 0.30 / (1.0 + 1.2 * dstar) + 0.055 * (1.0 - math.exp(-0.020 * dstar))


def crossing(shields, q, q_ref: float = Q_REF) -> float:
    """The tau* at which q* (seed means at increasing tau*) reaches q_ref (module
    docstring); NaN where q* never stays above it, or is above it from the first tau*."""
    t, q = np.asarray(shields, float), np.asarray(q, float)
    above = q > q_ref
    if not above[-1]:
        return math.nan
    k = len(q) - 1
    while k > 0 and above[k - 1]:
        k -= 1
    if k == 0:
        return math.nan  # above the reference already at the lowest tau* measured
    lo, hi, ref = (np.sign(v) * np.abs(v) ** (2.0 / 3.0) for v in (q[k - 1], q[k], q_ref))
    return float(t[k - 1] + (t[k] - t[k - 1]) * (ref - lo) / (hi - lo))


def threshold(shields, q, err, q_ref: float = Q_REF, draws: int = DRAWS,
              seed: int = 0) -> dict:
    """{tau_c, err, below, above, q_ref}: the model's threshold (crossing) from seed means
    q with their errors err at the Shields numbers `shields`, its error from `draws`
    draws of q, and the tau* it lies between (NaN where there is no crossing)."""
    order = np.argsort(shields)
    t = np.asarray(shields, float)[order]
    q = np.asarray(q, float)[order]
    e = np.nan_to_num(np.asarray(err, float)[order])
    tau_c = crossing(t, q, q_ref)
    out = dict(tau_c=tau_c, err=math.nan, below=math.nan, above=math.nan, q_ref=q_ref,
               draws=draws, undefined_draws=0)
    if math.isnan(tau_c):
        return out
    k = int(np.searchsorted(t, tau_c, side="right"))
    rng = np.random.default_rng(seed)
    sampled = np.array([crossing(t, q + e * rng.standard_normal(q.size), q_ref)
                        for _ in range(draws)])
    found = sampled[np.isfinite(sampled)]
    out.update(err=float(found.std(ddof=1)) if found.size > 1 else math.nan,
               below=float(t[k - 1]), above=float(t[k]),
               undefined_draws=int(draws - found.size))
    return out
