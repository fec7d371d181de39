"""A run against measured depth profiles: `bedload compare-data RUN DATA.csv`.

The data (reference/measured/: Frey 2014's flume, as Maurin et al. 2015 compare with it)
are the solid volume fraction phi and the mean streamwise particle velocity u_p at
heights z/d above the channel bottom. The run's grains are put on the data's grid and
compared there. Definitions (docs/measured.md says each again, with its reason):

- heights: z/d above the channel bottom, the fixed beads' mean centre plane: where
  Maurin et al. (2015) put the origin of the heights they compare with Frey's data (and
  the floor of their fluid, as of the native two-way column). Frames are read in flow
  coordinates (y - y_origin, meta.json), so the run's z = y + y_origin - y_bottom, y_bottom
  the mean centre of the fixed grains (0 without any). The data's z is the experiment's.
- the grid: one slab per data point, its edges half-way between neighbouring points (the
  end slabs as tall as their neighbour's half-spacing on the inner side, mirrored).
- phi of the run: the grains are spheres of diameter d confined between walls W apart
  (the channel width). phi = (volume of the spheres' slices in the slab) / (L W dz), L the
  periodic length: the measured volume fraction, where the 2-D analysis gives the disks'
  area fraction. Integrated over a grain the two differ by (2/3)(d / W). The fixed grains
  count (they are solid); their velocity is 0.
- u_p of the run: the slice-volume-weighted mean of the grains' vx in the slab, so that
  phi u_p is exactly the flux density, and the sum over the slabs of phi u_p dz is the
  flux per unit bed area inside the grid.
- Q* = sum over slabs of phi u_p dz / sqrt((s - 1) g cos(theta) d^3), the same rule for
  the run and the data (the rectangle rule on the data's grid). The run's own d, s, g and
  slope; the data's from the experiment (FREY2014) unless given.
- the moving layer: its bottom is the bed surface z_s, the lowest height from which u_p
  stays at or above U_FRACTION of its maximum up to the top of the layer z_t, the
  highest height where phi is at least PHI_TOP_FRACTION of its maximum. Found the same
  way in the run (on the data's grid) and in the data. Depth = z_t - z_s.
- the bed-load layer: the data's [z_s, z_t]; the RMS differences of phi and u_p (run -
  data) are over the data points inside it (u_p's over those where the run has grains:
  `rms_u_p_points` counts them).
- errors of the run's profiles: the jackknife over time batches, the batches chosen from
  the autocorrelation of the 2-D profiles' series (bedload.analysis.stats, profiles).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import AnalysisError
from ..results import Result, atomic_write, atomic_write_json
from . import profiles
from .sampling import Sample
from .stats import choose_batches, jackknife_table
from .window import window as make_window

COLUMNS = ("z_over_d", "phi", "u_p_m_per_s")
U_FRACTION = 0.1  # 1: the moving layer starts where u_p reaches 10 % of its maximum
PHI_TOP_FRACTION = 0.02  # 1: ... and ends where phi falls below 2 % of its maximum
CHANNEL_WIDTH = 6.5e-3  # m: Frey's (2014) channel, where the run's scene gives none
# the experiment's configuration (Maurin et al. 2015, Table of their runs; the README
# of reference/measured/): what the data's Q* is normalised with
FREY2014 = dict(diameter=6.0e-3, density_ratio=2.5, slope_rad=0.1, gravity=9.81)


@dataclass
class Data:
    """A measured profile: z/d (increasing), phi, u_p (m/s), and where it came from."""

    z: np.ndarray
    phi: np.ndarray
    u_p: np.ndarray
    source: str = ""

    @property
    def edges(self) -> np.ndarray:
        return slab_edges(self.z)


def read_data(path) -> Data:
    """DATA.csv with the columns z_over_d, phi, u_p_m_per_s (others ignored), or an
    AnalysisError saying what is wrong with it."""
    path = Path(path)
    if not path.is_file():
        raise AnalysisError(f"{path}: no such data file")
    try:
        table = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise AnalysisError(f"{path}: not a CSV table ({str(exc).splitlines()[0][:80]})") \
            from None
    missing = [c for c in COLUMNS if c not in table.columns]
    if missing:
        raise AnalysisError(f"{path}: no column {', '.join(missing)} (a data file has the "
                            f"columns {', '.join(COLUMNS)})")
    try:
        z, phi, u = (table[c].to_numpy(dtype=float) for c in COLUMNS)
    except (TypeError, ValueError):
        raise AnalysisError(f"{path}: the columns {', '.join(COLUMNS)} must hold numbers") \
            from None
    if len(z) < 3:
        raise AnalysisError(f"{path}: {len(z)} row(s); a profile needs three at least")
    if not (np.isfinite(z).all() and np.isfinite(phi).all() and np.isfinite(u).all()):
        raise AnalysisError(f"{path}: a value is empty or not finite")
    if not (np.diff(z) > 0).all():
        raise AnalysisError(f"{path}: z_over_d must increase from row to row")
    return Data(z, phi, u, str(path))


def slab_edges(z: np.ndarray) -> np.ndarray:
    """Edges of one slab around each height: half-way between neighbours; the end slabs
    reach as far outwards as inwards."""
    z = np.asarray(z, float)
    mid = 0.5 * (z[1:] + z[:-1])
    return np.concatenate([[2 * z[0] - mid[0]], mid, [2 * z[-1] - mid[-1]]])


def sphere_parts(y, edges):
    """The volumes (d^3) of spheres of diameter 1 centred at heights y (d) inside each
    slab [edges[k], edges[k+1]): pairs (volume, slab) over the slabs a sphere can span,
    volume 0 past the grid or the sphere. The parts outside the grid are not counted."""
    r = 0.5
    y = np.asarray(y, float)
    n = edges.size - 1
    first = np.clip(np.searchsorted(edges, y - r, side="right") - 1, 0, n - 1)
    step = float(np.min(np.diff(edges)))
    for m in range(int(math.ceil(2 * r / step)) + 2):
        k = first + m
        kc = np.minimum(k, n - 1)
        lo = np.clip(edges[kc] - y, -r, r)
        hi = np.clip(edges[kc + 1] - y, -r, r)
        yield np.where(k < n, _cap(hi, r) - _cap(lo, r), 0.0), kc


def _cap(s, r):
    """Volume of a sphere of radius r below s (from its centre, |s| <= r)."""
    return math.pi * (r * r * s - s**3 / 3.0 + 2.0 * r**3 / 3.0)


def moving_layer(z, phi, u_p) -> dict:
    """The moving layer of a profile (module docstring): bed surface z_s (its bottom),
    top z_t, depth; NaN where the profile has no grains or no motion."""
    z, phi, u_p = (np.asarray(a, float) for a in (z, phi, u_p))
    nan = dict(bed_surface_over_d=math.nan, top_over_d=math.nan, depth_over_d=math.nan,
               u_p_max_m_per_s=math.nan)
    ok = np.isfinite(phi)
    if not ok.any() or not np.nanmax(phi) > 0:
        return nan
    above = np.flatnonzero(ok & (phi >= PHI_TOP_FRACTION * np.nanmax(phi)))
    top = int(above[-1])
    u = np.where(np.isfinite(u_p), u_p, -np.inf)[: top + 1]
    u_max = float(u.max())
    if not u_max > 0:
        return dict(nan, top_over_d=float(z[top]))
    below = np.flatnonzero(u < U_FRACTION * u_max)
    bottom = int(below[-1]) + 1 if below.size else 0
    bottom = min(bottom, top)
    return dict(bed_surface_over_d=float(z[bottom]), top_over_d=float(z[top]),
                depth_over_d=float(z[top] - z[bottom]), u_p_max_m_per_s=u_max)


def q_star(edges, phi, u_p, d, density_ratio, gravity, slope_rad) -> float:
    """sum phi u_p dz over sqrt((s - 1) g cos(theta) d^3); edges in d, u_p in m/s."""
    flux = np.nansum(np.asarray(phi) * np.asarray(u_p) * np.diff(edges)) * d  # m^2/s
    return float(flux / math.sqrt((density_ratio - 1.0) * gravity * math.cos(slope_rad)
                                  * d**3))


@dataclass
class Comparison:
    """The run's profiles on the data's grid beside the data (`table`), and the numbers
    (`record`: data_comparison.json)."""

    table: pd.DataFrame
    record: dict
    data: Data = field(repr=False)


def run_slope(scene) -> tuple[float, str]:
    """The slope angle (rad) the run's Q* is normalised with, and where it came from."""
    fl = scene.fluid
    if fl.enabled and fl.drive == "slope" and fl.slope > 0:
        return math.asin(fl.slope), "fluid.slope (the sine of the angle)"
    return 0.0, ("none: the scene has no slope acting on the grains (fluid.slope is set "
                 "only for a flow driven by a slope); Q* uses cos(0) = 1")


def compare(result: Result, data: Data, channel_width: float | None = None,
            t_from: float | None = None, data_config: dict | None = None) -> Comparison:
    """The run `result` against the measured profile `data` (module docstring). The
    channel width: `channel_width`, else the scene's fluid.channel_width, else Frey's."""
    scene = result.scene
    if channel_width is not None:
        width_source = "--channel-width"
    elif scene.fluid.channel_width > 0:
        channel_width, width_source = scene.fluid.channel_width, "fluid.channel_width"
    else:
        channel_width = CHANNEL_WIDTH
        width_source = "Frey's channel (the scene gives no fluid.channel_width)"
    if scene.explicit:
        raise AnalysisError(f"{result.dir} is an explicit-body run: it has no bed and no "
                            f"channel bottom to align the data's heights with")
    if not (math.isfinite(channel_width) and channel_width > 0):
        raise AnalysisError(f"--channel-width {channel_width:g}: must be a positive number "
                            f"of metres")
    win = make_window(result, t_from)
    sample = Sample(result, win)
    d = sample.d
    if channel_width < d * (1 - 1e-9):
        raise AnalysisError(f"--channel-width {channel_width:g} m is narrower than the "
                            f"grains (d = {d:g} m)")
    y_origin = (result.meta.get("y_origin") or 0.0) / d
    batches = choose_batches(sample.n_frames, sample.frame_s, *profiles.batch_series(sample))
    edges = data.edges
    n = edges.size - 1
    rows = batches.index()

    def per_batch(values, heights):
        """Per-batch sums of values x (slice volume) in each slab, (batches, slabs)."""
        out = np.zeros(batches.n * n)
        for part, k in sphere_parts(heights, edges):
            w = np.broadcast_to(np.asarray(values, float), part.shape) * part
            out += np.bincount((rows[None, :] * n + k).ravel(), weights=w.ravel(),
                               minlength=batches.n * n)
        return out.reshape(batches.n, n)

    f = result.frames
    first = f[(f["t"] == sample.t[0]) & f["fixed"].to_numpy(bool)]
    z_fixed = first["y"].to_numpy() / d + y_origin  # d above the kernel's y = 0
    bottom = float(z_fixed.mean()) if z_fixed.size else 0.0
    z_fixed = z_fixed - bottom
    z_loose = sample.Y + y_origin - bottom  # (grain, frame), d above the channel bottom
    fixed_volume = np.zeros(n)
    for part, k in sphere_parts(z_fixed, edges):
        fixed_volume += np.bincount(k, weights=part, minlength=n)
    frames = np.bincount(rows, minlength=batches.n)[:, None] * 1.0
    sums = dict(frames=frames,
                volume=per_batch(1.0, z_loose) + frames * fixed_volume[None, :],
                flux=per_batch(sample.VX, z_loose),
                flux_all=np.bincount(rows, weights=sample.VX.sum(axis=0),
                                     minlength=batches.n)[:, None] * 1.0)
    slab = sample.width_d * (channel_width / d) * np.diff(edges)  # d^3: L W dz
    s = scene.specific_gravity
    g = scene.run.gravity
    slope, slope_source = run_slope(scene)
    norm = math.sqrt((s - 1.0) * g * math.cos(slope) * d**3) if g > 0 and s > 1 else math.nan
    sphere = math.pi / 6.0  # d^3

    def columns(t):
        with np.errstate(invalid="ignore", divide="ignore"):
            phi = t["volume"] / t["frames"] / slab
            u_p = np.where(t["volume"] > 0, t["flux"] / t["volume"], np.nan)
            inside = np.nansum(t["flux"] / t["frames"] / slab * np.diff(edges)) * d
            every = t["flux_all"][0] / t["frames"][0] * sphere / (sample.width_d
                                                                 * channel_width / d) * d
        return dict(phi=phi, u_p=u_p, q_star=np.array([inside / norm]),
                    q_star_all=np.array([every / norm]))

    def profile(t):
        c = columns(t)
        return dict(phi=c["phi"], u_p=c["u_p"])

    def fluxes(t):
        c = columns(t)
        return dict(q_star=c["q_star"], q_star_all=c["q_star_all"])

    est = dict(jackknife_table(profile, sums, inflation=batches.inflation),
               **jackknife_table(fluxes, sums, inflation=batches.inflation))
    phi, phi_err = est["phi"]
    u_p, u_p_err = est["u_p"]
    table = pd.DataFrame(dict(z_over_d=data.z, z_lo_over_d=edges[:-1], z_hi_over_d=edges[1:],
                              phi_data=data.phi, u_p_data_m_per_s=data.u_p,
                              phi_run=phi, phi_run_err=phi_err, u_p_run_m_per_s=u_p,
                              u_p_run_err_m_per_s=u_p_err))
    cfg = dict(FREY2014, **(data_config or {}))
    q_data = q_star(edges, data.phi, data.u_p, cfg["diameter"], cfg["density_ratio"],
                    cfg["gravity"], cfg["slope_rad"])
    layer_data = moving_layer(data.z, data.phi, data.u_p)
    layer_run = moving_layer(data.z, phi, u_p)
    lo, hi = layer_data["bed_surface_over_d"], layer_data["top_over_d"]
    inside = (data.z >= lo - 1e-9) & (data.z <= hi + 1e-9) if math.isfinite(lo) else \
        np.zeros(n, bool)
    table["in_bedload_layer"] = inside

    def rms(a, b):
        """Over the layer's points where both are known (the run's u_p is not where it
        has no grain)."""
        diff = (np.asarray(a) - np.asarray(b))[inside]
        diff = diff[np.isfinite(diff)]
        return (float(np.sqrt(np.mean(diff**2))) if diff.size else math.nan), int(diff.size)

    record = dict(
        run=str(result.dir), engine=result.meta.get("engine"), data=data.source,
        **win.record(), n_frames=sample.n_frames, blocks=batches.record(),
        run_diameter_m=d, run_specific_gravity=s, run_gravity=g, run_slope_rad=slope,
        run_slope_source=slope_source, channel_width_m=channel_width,
        channel_width_source=width_source, channel_bottom_over_d=bottom,
        conversion="phi = volume of the spheres' slices (diameter d) in the slab / "
                   "(L W dz); the 2-D area fraction times (2/3)(d/W) over a whole grain",
        y_origin_over_d=y_origin, data_config=cfg,
        q_star_data=q_data, q_star_run=float(est["q_star"][0][0]),
        q_star_run_err=float(est["q_star"][1][0]),
        q_star_run_all=float(est["q_star_all"][0][0]),
        q_star_run_all_err=float(est["q_star_all"][1][0]),
        run_top_over_d=float(np.max(z_loose)) + 0.5,
        flux_share_inside_grid=(float(est["q_star"][0][0] / est["q_star_all"][0][0])
                                if est["q_star_all"][0][0] != 0 else math.nan),
        moving_layer_rule=f"bottom (bed surface): the lowest z from which u_p stays >= "
                          f"{U_FRACTION:g} of its maximum up to the top; top: the highest "
                          f"z where phi >= {PHI_TOP_FRACTION:g} of its maximum",
        moving_layer_data=layer_data, moving_layer_run=layer_run,
        bedload_layer_over_d=[lo, hi], bedload_layer_points=int(inside.sum()),
        rms_phi=rms(phi, data.phi)[0], rms_u_p_m_per_s=rms(u_p, data.u_p)[0],
        rms_u_p_points=rms(u_p, data.u_p)[1])
    record["rms_u_p_over_u_max_data"] = record["rms_u_p_m_per_s"] / layer_data[
        "u_p_max_m_per_s"] if layer_data["u_p_max_m_per_s"] > 0 else math.nan
    return Comparison(table, record, data)


def figure(comparison: Comparison, label: str = "run"):
    """phi and u_p against z/d, the run (with its errors) against the data, side by side
    (as Maurin et al. 2015 draw theirs); a matplotlib Figure that pyplot does not hold."""
    from .figures import subplots
    t, r = comparison.table, comparison.record
    fig, (a, b) = subplots(1, 2, figsize=(8, 5), sharey=True)
    a.plot(t["phi_data"], t["z_over_d"], "o", ms=3, color="k", mfc="none", label="data")
    a.errorbar(t["phi_run"], t["z_over_d"], xerr=t["phi_run_err"], color="tab:red",
               lw=1.2, label=label)
    b.plot(t["u_p_data_m_per_s"], t["z_over_d"], "o", ms=3, color="k", mfc="none",
           label="data")
    b.errorbar(t["u_p_run_m_per_s"], t["z_over_d"], xerr=t["u_p_run_err_m_per_s"],
               color="tab:red", lw=1.2, label=label)
    lo, hi = r["bedload_layer_over_d"]
    for ax in (a, b):
        if math.isfinite(lo):
            ax.axhspan(lo, hi, color="0.9", zorder=0)
        ax.grid(alpha=0.3)
    a.set_xlabel("solid fraction phi")
    b.set_xlabel("particle velocity u_p (m/s)")
    a.set_ylabel("z / d (above the channel bottom)")
    b.legend(loc="lower right", fontsize=8)
    fig.suptitle(f"Q* run {r['q_star_run']:.3g} +- {r['q_star_run_err']:.2g}, data "
                 f"{r['q_star_data']:.3g}; RMS phi {r['rms_phi']:.2g}, u_p "
                 f"{r['rms_u_p_m_per_s']:.2g} m/s (shaded: bed-load layer)", fontsize=9)
    return fig


def write(comparison: Comparison, out, figures: bool = True) -> list[Path]:
    """data_profiles.csv, data_comparison.json and figure.png/.svg into `out`."""
    from .figures import save
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    text = comparison.table.to_csv(index=False, float_format="%.10g").encode()
    atomic_write(out / "data_profiles.csv", lambda fh: fh.write(text))
    paths = [out / "data_profiles.csv"]
    if figures:
        paths += save(figure(comparison), out / "figure")
    atomic_write_json(out / "data_comparison.json", _json(comparison.record))
    paths.append(out / "data_comparison.json")
    return paths


def _json(obj):
    """NaN as null: data_comparison.json is strict JSON."""
    if isinstance(obj, dict):
        return {k: _json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def main(args) -> int:
    """`bedload compare-data RUN DATA.csv [--out DIR]`."""
    from ..results import open_result
    from ..data import measured_file, measured_names
    path = Path(args.data)
    if not path.is_file() and path.name.removesuffix(".csv") in measured_names():
        path = Path(str(measured_file(path.name)))  # a shipped data set, by name
    for name in ("data_diameter", "data_density_ratio", "data_slope"):
        value = getattr(args, name)
        low = 1.0 if name == "data_density_ratio" else 0.0
        if value is not None and not (math.isfinite(value) and value >= low
                                      and (value > low or name == "data_slope")):
            raise AnalysisError(f"--{name.replace('_', '-')} {value:g}: must be a finite "
                                f"number {'>=' if name == 'data_slope' else '>'} {low:g}")
    data = read_data(path)  # the user's file first: a typo there is the quick error
    result = open_result(args.run_dir)
    config = {k: v for k, v in dict(diameter=args.data_diameter,
                                    density_ratio=args.data_density_ratio,
                                    slope_rad=args.data_slope).items() if v is not None}
    comparison = compare(result, data, channel_width=args.channel_width, t_from=args.t_from,
                         data_config=config)
    out = Path(args.out) if args.out else result.dir / "measured" / path.stem
    write(comparison, out, figures=not args.no_figures)
    r = comparison.record
    print(f"Q* run {r['q_star_run']:.4g} +- {r['q_star_run_err']:.2g} (on the data's grid; "
          f"{r['q_star_run_all']:.4g} over every grain), data {r['q_star_data']:.4g}; "
          f"moving layer {r['moving_layer_run']['depth_over_d']:.3g} d (data "
          f"{r['moving_layer_data']['depth_over_d']:.3g} d); RMS in the bed-load layer: "
          f"phi {r['rms_phi']:.3g}, u_p {r['rms_u_p_m_per_s']:.3g} m/s -> {out}")
    sys.stdout.flush()  # the summary first, then the note, on a terminal or a pipe
    share = r["flux_share_inside_grid"]
    if math.isfinite(share) and abs(share) < 0.9:
        print(f"note: {100 * share:.3g} % of the run's flux lies on the data's grid (z = "
              f"{comparison.data.edges[0]:.3g} .. {comparison.data.edges[-1]:.3g} d; the "
              f"run's grains reach {r['run_top_over_d']:.3g} d): the run's bed is not the "
              f"experiment's", file=sys.stderr)
    return 0


SUMMARY_COLUMNS = ("data", "sweep", "code", "coupling", "columns", "seeds", "q_star_run", "q_star_run_err",
                   "q_star_run_all", "q_star_run_all_err", "q_star_data", "rms_phi",
                   "rms_u_p_m_per_s", "moving_layer_run_d", "moving_layer_data_d",
                   "bed_surface_run_d", "bed_surface_data_d")


def seed_summary(rows: pd.DataFrame) -> pd.DataFrame:
    """The comparisons of several seeds of one setup (a row each: the measured stage's
    table, bedload.campaign.stages) as one row per data set, sweep, code, coupling and
    periodic length: Q* of the run as the seeds' mean with its error (bedload.analysis.stats.
    seed_mean: the larger of the runs' own errors propagated and the seeds' spread over
    sqrt(n)); the RMS differences, the moving layer and the bed surface as the seeds'
    means; the data's own values."""
    from .stats import seed_mean
    out = []
    keys = ["data", "sweep", "code", "coupling", "columns"]
    for (data, sweep, code, coupling, columns), g in rows.groupby(keys, sort=False):
        row = dict(data=data, sweep=sweep, code=code, coupling=coupling, columns=int(columns),
                   seeds=len(g))
        for q in ("q_star_run", "q_star_run_all"):
            row[q], row[f"{q}_err"], _ = seed_mean(g[q], g[f"{q}_err"])
        for name in ("rms_phi", "rms_u_p_m_per_s", "moving_layer_run_d", "bed_surface_run_d"):
            row[name] = float(g[name].mean())
        for name in ("q_star_data", "moving_layer_data_d", "bed_surface_data_d"):
            row[name] = float(g[name].iloc[0])
        out.append(row)
    return pd.DataFrame(out, columns=list(SUMMARY_COLUMNS))
