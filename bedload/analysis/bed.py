"""The packed bed measured: its order, contacts, solid fraction and surface, from the
frame at the end of the packing (t = 0 of the sheared clock). Definitions:
docs/analysis.md, "The packed bed".

- psi_6: the bond-orientational order of grain j, psi_6(j) = (1/N_j) sum_k
  exp(6 i theta_jk) over its N_j neighbours k (centres closer than CUTOFF d, minimum
  image across the periodic seam; the fixed row counts as neighbours), theta_jk the
  angle of the bond from j to k. |psi_6| = 1 where every bond is a multiple of 60
  degrees from the others (a hexagonal crystal, its surface included); it is about
  sqrt(pi / (4 N_j)) for bonds at random angles. Its mean is over the loose grains.
- coordination: the frames' `ncontact` (every code counts the pairs in contact there),
  averaged over the loose grains; a contact with the fixed row counts.
- solid fraction: the area of the disks (diameter d, the fixed row included) in
  horizontal slabs SOLID_BIN d tall, cut exactly by the slab edges, over the slab's area.
- surface grains: the highest loose grain in each of the floor(width / d) columns of
  equal width; the roughness is the standard deviation of their centre elevations.
- exposure: the fraction of a grain's frontal disk above the zero-velocity level
  k_s/30 of the flow, the fraction over which the model lets it feel the flow
  (bedload.flow.exposed_fraction, `fluid.exposure = "area"`); its exposed frontal area
  is that fraction of A2 d^2.

Lengths are in d, elevations from the flow origin (as every analysis reads frames).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..constants import A2, KS_OVER_Z0, REST_SPEED
from ..errors import AnalysisError
from ..flow import exposed_fraction
from ..geometry import close_pairs
from ..results import Result
from .sampling import Grid, disk_parts

CUTOFF = 1.2  # d: neighbours of psi_6: beyond the first shell of a hexagonal packing (1 d),
#               short of its second (sqrt 3 d)
SOLID_BIN = 0.25  # d: slabs of the solid fraction profile, a quarter of a grain: fine
#                   enough to show the layers of a crystal (sqrt(3)/2 d apart)
CRYSTALLINE = 0.9  # |psi_6| at or above which a grain counts as in a hexagonal crystal
EXPOSURE_BINS = np.linspace(0.0, 1.0, 11)  # the histogram of the exposed fractions
BULK_MARGIN = 1.0  # d: the bulk is the bed 1 d above the fixed row and 1 d below the surface


def bonds(x, y, width: float, cutoff: float):
    """(i, j, dx, dy) of every pair of centres closer than `cutoff`, the bond from i to
    j taken across the periodic seam where that is shorter (minimum image in x)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    pairs = close_pairs(x, y, width, cutoff, every=True)
    i, j = pairs[:, 0], pairs[:, 1]
    dx = x[j] - x[i]
    dx -= width * np.round(dx / width)
    return i, j, dx, y[j] - y[i]


def psi6(x, y, width: float, cutoff: float = CUTOFF):
    """psi_6 of every centre (complex; 0 where a centre has no neighbour) and its number
    of neighbours. The cutoff must be under half the width, so that no two images of
    one grain are both neighbours."""
    if not cutoff < 0.5 * width:
        raise AnalysisError(f"psi_6 needs a cutoff ({cutoff:g}) under half the periodic width "
                            f"({width:g})")
    n = np.asarray(x).size
    i, j, dx, dy = bonds(x, y, width, cutoff)
    # the bond from k to j points the other way, theta + pi: the same exp(6 i theta)
    phase = np.exp(6j * np.arctan2(dy, dx))
    total = np.zeros(n, complex)
    np.add.at(total, i, phase)
    np.add.at(total, j, phase)
    neighbours = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    return np.where(neighbours > 0, total / np.maximum(neighbours, 1), 0.0), neighbours


def solid_fraction(y, width: float, grid: Grid) -> np.ndarray:
    """The area fraction of disks of diameter 1 centred at elevations y in each bin of
    `grid` across a periodic width (all in d): exact circle-slab intersections."""
    y = np.asarray(y, float)
    area = np.zeros(grid.n)
    for part, k in disk_parts(y, grid):
        area += np.bincount(k, weights=part, minlength=grid.n)
    return area / (width * grid.step)


def surface_grains(x, y, width: float) -> np.ndarray:
    """Indices of the highest centre in each of floor(width) columns of equal width
    (width in d); a column that holds no centre has none."""
    x, y = np.mod(np.asarray(x, float), width), np.asarray(y, float)
    columns = max(1, int(width // 1.0))
    column = np.minimum((x * (columns / width)).astype(np.int64), columns - 1)
    order = np.lexsort((-y, column))  # by column, the highest first
    first = np.ones(order.size, bool)
    first[1:] = column[order][1:] != column[order][:-1]
    return np.sort(order[first])


@dataclass
class Bed:
    """The measures of one packed bed: `grains` (one row a grain), `profile` (the solid
    fraction against elevation) and `record` (bed.json: the bed's numbers)."""

    grains: pd.DataFrame
    profile: pd.DataFrame
    record: dict


def measure(frame: pd.DataFrame, width_d: float, d: float, ks_over_d: float,
            preparation: str = "") -> Bed:
    """The bed of one frame (a result's frame: metres, y from the flow origin)."""
    x = frame["x"].to_numpy() / d
    y = frame["y"].to_numpy() / d
    fixed = frame["fixed"].to_numpy().astype(bool)
    loose = ~fixed
    if not loose.any():
        raise AnalysisError("the frame holds no loose grain")
    if CUTOFF < 0.5 * width_d:
        psi, neighbours = psi6(x, y, width_d)
    else:  # a strip too narrow for the cutoff: a grain would neighbour two images of one
        psi, neighbours = np.full(x.size, np.nan), np.full(x.size, -1)
    ncontact = frame["ncontact"].to_numpy()
    top = np.zeros(x.size, bool)
    top[np.flatnonzero(loose)[surface_grains(x[loose], y[loose], width_d)]] = True
    phi = exposed_fraction(y, 0.5, ks_over_d / KS_OVER_Z0)
    grains = pd.DataFrame(dict(id=frame["id"].to_numpy(), x_over_d=x, y_over_d=y, fixed=fixed,
                               psi6_abs=np.abs(psi), neighbours=neighbours, ncontact=ncontact,
                               surface=top, exposed_fraction=phi))
    grid = Grid.covering(float(y.min()) - 0.5, float(y.max()) + 0.5, SOLID_BIN)
    profile = pd.DataFrame(dict(y_over_d=grid.centres,
                                solid_fraction=solid_fraction(y, width_d, grid)))
    lo = float(y[fixed].max()) + BULK_MARGIN if fixed.any() else float(y.min()) + BULK_MARGIN
    hi = float(y[top].mean()) - BULK_MARGIN
    bulk = (float(solid_fraction(y, width_d, Grid(lo, hi - lo, 1))[0]) if hi - lo >= 1.0
            else None)  # a bed too thin to have a bulk
    counts, _ = np.histogram(phi[top], EXPOSURE_BINS)
    a = np.abs(psi[loose])
    ordered = bool(np.isfinite(a).all())
    record = dict(
        preparation=preparation, t=float(frame["t"].iloc[0]), n_loose=int(loose.sum()),
        width_d=width_d, cutoff_d=CUTOFF, psi6_mean=float(a.mean()) if ordered else None,
        psi6_std=float(a.std()) if ordered else None,
        crystalline_fraction=float((a >= CRYSTALLINE).mean()) if ordered else None,
        crystalline_threshold=CRYSTALLINE, coordination=float(ncontact[loose].mean()),
        solid_fraction_bulk=bulk, bulk_from_d=lo, bulk_to_d=hi, solid_bin_d=SOLID_BIN,
        surface_grains=int(top.sum()), surface_mean_d=float(y[top].mean()),
        roughness_d=float(y[top].std()),
        exposure_mean=float(phi[top].mean()), exposure_std=float(phi[top].std()),
        exposure_min=float(phi[top].min()), exposure_max=float(phi[top].max()),
        exposed_area_mean_d2=float(A2 * phi[top].mean()),
        exposed_grains=int((phi[loose] > 0).sum()),
        exposure_histogram=dict(edges=EXPOSURE_BINS.tolist(), counts=counts.tolist()))
    return Bed(grains, profile, record)


def packed_frame(result: Result) -> pd.DataFrame | None:
    """The bed as the sheared stage starts: the last frame at or before t = 0 (the end
    of the packing; the bodies as placed in an explicit scene); None without one."""
    f = result.frames
    if not len(f):
        return None
    times = f["t"].to_numpy()
    before = times[times <= 1e-12]
    if not before.size:
        return None
    return f[times == before.max()].reset_index(drop=True)


def rest_time(result: Result) -> float | None:
    """Seconds from the start of the packing to its last frame at which a loose grain
    moved at REST_SPEED or faster (0.0: none did); None without a packing stage or an
    energy stream (meta.json's `packing` says whether it ended at rest)."""
    scene = result.scene
    if scene.explicit or scene.time.packing <= 0:
        return None
    e = result.energy
    if not len(e):  # a result written without its energy stream
        return None
    t = e["t"].to_numpy()
    moving = t[(e["vmax"].to_numpy() >= REST_SPEED) & (t <= 1e-12)]
    return float(moving.max() + scene.time.packing) if moving.size else 0.0


def measure_result(result: Result) -> Bed | None:
    """The bed of `result` at the end of its packing, with when it came to rest; None
    where it has no such frame."""
    frame = packed_frame(result)
    if frame is None:
        return None
    scene = result.scene
    d = scene.particles.diameter
    preparation = "explicit" if scene.explicit else scene.bed.preparation
    bed = measure(frame, scene.width / d, d, scene.fluid.ks_over_d, preparation)
    bed.record.update(packing_s=None if scene.explicit else scene.time.packing,
                      rest_time_s=rest_time(result), rest_speed=REST_SPEED)
    return bed

