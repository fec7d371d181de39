"""Figures of the paper (Figs. 2-11) from analyses, each written as PNG and SVG.
Elevations in y/d from the flow origin; error bars are the batch-averaged errors.

Single runs: `analysis_figures`. Several results side by side (cases of a sweep, codes of
a cross-check): `profile_figure`, `layers_figure`, `transport_figure` take tables keyed
by a label.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ..results import Result
from . import formulas
from .modes import MODES, NAMES

FORMATS = ("png", "svg")
SVG = {"svg.fonttype": "none"}  # text as text: small, quick SVG files
MARGINS = dict(left=0.1, right=0.97, bottom=0.13, top=0.88)  # fixed: tight_layout is slow
DPI = 110
MODE_COLOURS = dict(suspension="tab:blue", transition="tab:purple", saltation="tab:orange",
                    sheetflow="tab:green", rest="0.6")

# the profile figures: name -> (columns, x label, title)
PROFILES = {
    "fig4_modes": ([f"p_{m}" for m in MODES], "existence probability",
                   "Fig. 4: moving modes"),
    "fig5_number_density": (["number_density", "solid_fraction"],
                            "n (grain centres per d^2), solid fraction",
                            "Fig. 5: number density"),
    "fig6_velocity": (["up_over_ustar", "U_over_ustar"], "velocity / u*",
                      "Fig. 6: grain velocity u_p, flow U"),
    "fig9_drag_mean": (["fdx_mean", "fdy_mean"], "mean fluid force on a grain (N)",
                       "Fig. 9: mean drag on a grain"),
    "fig10_drag_std": (["fdx_std", "fdy_std"], "std of the fluid force on a grain (N)",
                       "Fig. 10: drag fluctuation"),
}
COLLISIONS = (("collision_frequency", "collisions per grain per second"),
              ("free_path_over_d", "mean free path between collisions (d)"))


def subplots(nrows: int = 1, ncols: int = 1, figsize=None, **kwargs):
    """(figure, axes) as pyplot.subplots gives them, on a figure pyplot does not hold: it
    needs no backend chosen (drawn by savefig's own canvas) and no closing."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def save(fig, target) -> list:
    """Write fig. target: a path without suffix (written as .png and .svg), a path with
    one (that format), or a file object (PNG). Returns what was written."""
    if hasattr(target, "write"):
        fig.savefig(target, format="png", dpi=DPI)
        return [target]
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    paths = [target] if target.suffix else [target.with_suffix(f".{f}") for f in FORMATS]
    with matplotlib.rc_context(SVG):
        for path in paths:
            fig.savefig(path, dpi=DPI)
    return paths


def snapshots(result: Result, target, times=None, count: int = 4) -> list:
    """Fig. 2: the grains at `count` times of the sheared run."""
    f = result.frames
    d = result.scene.particles.diameter
    width = result.scene.width / d
    all_t = np.sort(f["t"].unique())
    if times is None:
        sheared = all_t[all_t >= 0.0]
        times = sheared[np.linspace(0, sheared.size - 1, count).astype(int)]
    fig, axes = subplots(1, len(times), figsize=(2.2 * len(times), 6), sharey=True)
    for ax, t in zip(np.atleast_1d(axes), times):
        fr = f[f["t"] == all_t[np.abs(all_t - t).argmin()]]
        patches = [Circle((x, y), 0.5) for x, y in zip(fr["x"] / d, fr["y"] / d)]
        colours = np.where(fr["fixed"], "0.3", "tab:orange")
        ax.add_collection(PatchCollection(patches, facecolor=colours, edgecolor="k", lw=0.4))
        ax.axhline(0.0, color="tab:blue", lw=0.8, ls="--")
        ax.set_xlim(0, width)
        ax.set_ylim(f["y"].min() / d - 1, max(5.0, fr["y"].max() / d + 1))
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        ax.set_xlabel("x/d")
    np.atleast_1d(axes)[0].set_ylabel("y/d")
    fig.suptitle(f"Fig. 2: snapshots, tau* = {result.scene.fluid.shields:g}")
    fig.subplots_adjust(**MARGINS)
    return save(fig, target)


def trajectories(result: Result, target, count: int = 5) -> list:
    """Fig. 3: the trajectories of the `count` grains that travelled farthest in the
    default window (bedload.analysis.window), coloured by moving mode."""
    from .modes import classify
    from .sampling import Sample
    from .window import window
    sample = Sample(result, window(result))
    return save(_trajectories(sample, classify(sample).step_mode, count), target)


def _trajectories(sample, step_mode, count: int = 5):
    travel = sample.X[:, -1] - sample.X[:, 0]
    rows = np.argsort(travel)[::-1][:count]
    fig, ax = subplots(figsize=(9, 3.5))
    for r in rows:
        points = np.stack([sample.X[r], sample.Y[r]], axis=1)
        segments = np.stack([points[:-1], points[1:]], axis=1)
        colours = [MODE_COLOURS[NAMES[k]] for k in step_mode[r, 1:]]
        ax.add_collection(LineCollection(segments, colors=colours, lw=0.8, rasterized=True))
    if rows.size:
        ax.set_xlim(sample.X[rows].min(), sample.X[rows].max())
        ax.set_ylim(sample.Y[rows].min() - 1, sample.Y[rows].max() + 1)
    ax.axhline(0.0, color="k", lw=0.5, ls="--")
    for name, colour in MODE_COLOURS.items():
        ax.plot([], [], color=colour, label=name)
    ax.set_xlabel("x/d (unwrapped)")
    ax.set_ylabel("y/d")
    ax.set_title(f"Fig. 3: trajectories of the {rows.size} farthest travellers, "
                 f"tau* = {sample.scene.fluid.shields:g}")
    ax.legend(fontsize=7, ncol=len(MODE_COLOURS))
    fig.subplots_adjust(**MARGINS)
    return fig


def packing_energy(result: Result, target) -> list:
    e = result.energy
    fig, ax = subplots(figsize=(6, 3.5))
    ax.semilogy(e["t"], e["ke"].clip(lower=1e-20), label="kinetic energy (J)")
    ax.semilogy(e["t"], e["vmax"].clip(lower=1e-12), label="max speed (m/s)")
    ax.axvline(0.0, color="k", lw=0.5, ls="--")
    ax.set_xlabel("t (s); packing for t < 0")
    ax.legend(fontsize=8)
    fig.subplots_adjust(**MARGINS)
    return save(fig, target)


def profile_figure(tables: dict, columns, xlabel: str, title: str, stem: Path,
                   panels=None) -> list[Path]:
    """Profiles against y/d, one line per (table, column), with error bars where the
    table has <column>_err. tables: {label: profiles DataFrame}. panels: several
    ((columns, xlabel), ...) side by side instead of one (columns, xlabel)."""
    panels = panels or ((columns, xlabel),)
    fig, axes = subplots(1, len(panels), figsize=(4.8 * len(panels), 6), sharey=True,
                         squeeze=False)
    for ax, (cols, label_x) in zip(axes[0], panels):
        _profiles_on(ax, tables, cols)
        ax.set_xlabel(label_x)
    axes[0][0].set_ylabel("y/d")
    fig.suptitle(title, fontsize=9)
    fig.subplots_adjust(left=0.13 / len(panels), right=0.97, bottom=0.09, top=0.93,
                        wspace=0.08)
    return save(fig, stem)


def _profiles_on(ax, tables, columns):
    for label, table in tables.items():
        for column in columns:
            if column not in table or not np.isfinite(table[column]).any():
                continue
            name = column if len(tables) == 1 else f"{label}: {column}"
            err = table.get(column + "_err")
            ax.errorbar(table[column], table["y_over_d"], xerr=err, lw=1.0, elinewidth=0.5,
                        capsize=0, label=name)
    ax.axhline(0.0, color="k", lw=0.5, ls="--")
    if ax.get_legend_handles_labels()[0]:  # the origin's line alone is no data
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "not measured in this result", ha="center", transform=ax.transAxes)


def layers_figure(layers: dict, stem: Path) -> list[Path]:
    """Fig. 7: thickness of each mode's layer, whole and pure, against tau*.
    layers: {tau*: modes.csv table (mode, definition, thickness_over_d and its _err)}."""
    fig, axes = subplots(1, 2, figsize=(9, 3.8), sharey=True)
    taus = sorted(layers)
    for ax, layer in zip(axes, ("whole", "pure")):
        for mode in MODES:
            rows = [layers[t][(layers[t]["mode"] == mode) & (layers[t]["definition"] == layer)]
                    for t in taus]
            ax.errorbar(taus, [float(r["thickness_over_d"].iloc[0]) for r in rows],
                        yerr=[float(r["thickness_over_d_err"].iloc[0]) for r in rows], marker="o",
                        color=MODE_COLOURS[mode], label=mode, capsize=2)
        ax.set_xscale("log")
        ax.set_xlabel("tau*")
        ax.set_title(f"{layer} layer", fontsize=9)
    axes[0].set_ylabel("thickness (d)")
    axes[0].legend(fontsize=7)
    fig.suptitle("Fig. 7: thickness of the moving layers")
    fig.subplots_adjust(**MARGINS)
    return save(fig, stem)


def transport_figure(points: dict, stem: Path) -> list[Path]:
    """Fig. 8: q* against tau* beside the empirical formulas.
    points: {label: (tau* array, q* array, q* error array)}."""
    fig, ax = subplots(figsize=(6, 4.5))
    taus = np.geomspace(0.03, 5.0, 200)
    curves = formulas.evaluate(taus)
    names = dict(zip(formulas.table()["id"], formulas.table()["name"]))
    for fid in curves:
        ax.plot(taus, curves[fid], lw=0.8, label=names[fid])
    for label, (tau, q, err) in points.items():
        ax.errorbar(tau, q, yerr=err, marker="o", ls="none", capsize=3, color="k"
                    if len(points) == 1 else None, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(1e-3, 300)
    ax.set_xlabel("tau*")
    ax.set_ylabel("q*")
    ax.set_title("Fig. 8: transport rate", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    fig.subplots_adjust(**MARGINS)
    return save(fig, stem)


def analysis_figures(analysis, out: Path) -> list[Path]:
    """Every figure of one analysis into directory `out`."""
    out = Path(out)
    result, tau = analysis.result, analysis.sample.scene.fluid.shields
    paths = snapshots(result, out / "fig2_snapshots")
    paths += save(_trajectories(analysis.sample, analysis.trajectories.step_mode),
                  out / "fig3_trajectories")
    for name, (columns, xlabel, title) in PROFILES.items():
        paths += profile_figure({"": analysis.profiles}, columns, xlabel,
                                f"{title}, tau* = {tau:g}", out / name)
    paths += profile_figure({"": analysis.profiles}, None, None,
                            f"Fig. 11: collisions, tau* = {tau:g} "
                            f"(method: {analysis.collision_method})",
                            out / "fig11_collisions",
                            panels=[([c], x) for c, x in COLLISIONS])
    paths += layers_figure({tau: analysis.layers}, out / "fig7_layers")
    t = analysis.transport
    paths += transport_figure({"flux": ([tau], [t["q_star"]], [t["q_star_err"]]),
                               "seam crossings": ([tau], [t["q_star_crossings"]],
                                                  [t["q_star_crossings_err"]])},
                              out / "fig8_transport")
    return paths
