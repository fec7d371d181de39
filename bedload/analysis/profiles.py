"""Time-averaged profiles against y/d: number density and solid area fraction (the
paper's Fig. 5), mean particle velocity beside the fluid's (Fig. 6), the mean and the
standard deviation of the fluid force on a grain (Figs. 9, 10).

Each profile is a function of per-batch sums (`SUMS` names them), so its error is the
jackknife over batches (bedload.analysis.stats).

- number_density: grain centres per unit area of the x-y plane, in 1/d^2, so that the
  sum of n * (bin height) * (domain width) over the bins, in d, is the number of loose
  grains.
- solid_fraction: the area of the grains' disks (diameter d) in the bin over the bin's
  area.
- up_over_ustar: mean streamwise velocity of the grains in the bin over u*;
  U_over_ustar: the log law of the carrier flow at the bin centre (the flow a grain's
  centre would see) over u*.
- fdx_mean, fdy_mean, fdx_std, fdy_std: mean and standard deviation of the fluid force
  on the grains in the bin, N; fdx_density and fdy_density are the mean force per unit
  area, n * mean (N / d^2), which is the interphase force term of a two-phase model.
"""

from __future__ import annotations

import numpy as np

from ..flow import log_law
from .sampling import Sample
from .stats import ratio

# the per-batch sums each profile is a function of
FORCE_SUMS = ("fdx", "fdx2", "fdy", "fdy2")


def batch_series(sample: Sample):
    """The per-frame series whose autocorrelation sets the batches of the profiles: the
    grains and their streamwise velocity in each bin."""
    return sample.sums(), sample.sums(sample.VX)


def profile_sums(sample: Sample, batches) -> dict:
    sums = dict(frames=np.bincount(batches.index(), minlength=batches.n)[:, None] * 1.0,
                count=sample.sums(batches=batches), area=sample.area_sums(batches=batches),
                vx=sample.sums(sample.VX, batches=batches))
    if sample.FDX is not None:
        for name, force in (("fdx", sample.FDX), ("fdy", sample.FDY)):
            sums[name] = sample.sums(force, batches=batches)
            sums[name + "2"] = sample.sums(force**2, batches=batches)
    return sums


def profile_columns(s: dict, sample: Sample) -> dict:
    """The profiles from totals of the sums (one value per bin)."""
    strip = sample.width_d * sample.grid.step  # d^2: the area of a bin
    u_star = sample.u_star if sample.u_star > 0 else np.nan
    n = ratio(s["count"], s["frames"]) / strip
    out = dict(number_density=n, solid_fraction=ratio(s["area"], s["frames"]) / strip,
               up_over_ustar=ratio(s["vx"], s["count"]) / u_star)
    nan = np.full(sample.grid.n, np.nan)
    for axis in ("fdx", "fdy"):
        if axis in s:
            mean = ratio(s[axis], s["count"])
            var = ratio(s[axis + "2"], s["count"]) - mean**2
            out[axis + "_mean"] = mean
            out[axis + "_std"] = np.sqrt(np.maximum(var, 0.0))
            out[axis + "_density"] = n * mean
        else:
            out.update({axis + "_mean": nan, axis + "_std": nan, axis + "_density": nan})
    return out


def fluid_velocity(sample: Sample) -> np.ndarray:
    """U / u* at the bin centres (the log law of the carrier flow, the surface value
    above the water depth)."""
    scene = sample.scene
    if sample.u_star <= 0:
        return np.full(sample.grid.n, np.nan)
    y = np.minimum(sample.grid.centres * sample.d, scene.fluid.depth)
    return log_law(y, sample.u_star, scene.fluid.ks_over_d * sample.d) / sample.u_star
