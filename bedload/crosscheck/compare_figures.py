"""The figures of `bedload compare` (PNG and SVG in OUT/figures): q* of every run with
its error and the band the reference allows, and the compared profiles of every run
against y/d with their errors. Drawn on matplotlib.figure.Figure, not pyplot: no global
figure state, nothing to close."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..results import atomic_write
from .sheared import PROFILES

FORMATS = ("png", "svg")
DPI = 110
LABELS = dict(number_density="n (grain centres per d^2)", up_over_ustar="u_p / u*",
              fdx_mean="mean drag, x (N)", fdy_mean="mean fluid force, y (N)",
              fdx_std="std of the drag, x (N)", collision_frequency="collisions per grain per s",
              free_path_over_d="free path (d)")
PANELS = PROFILES + ("collision_frequency", "free_path_over_d")


def _save(fig: Figure, target: Path) -> list[Path]:
    paths = []
    for ext in FORMATS:
        path = target.with_suffix(f".{ext}")
        atomic_write(path, lambda fh, ext=ext: fig.savefig(fh, format=ext, dpi=DPI))
        paths.append(path)
    return paths


def transport(c, target: Path) -> list[Path]:
    """q* by the flux and by the seam crossings of every run; the shaded band is the
    reference's q* +- K combined errors of a run with the reference's own error."""
    k = c.tolerances["sheared.q_star"]["value"]
    fig = Figure(figsize=(max(4.0, 1.2 * len(c.runs) + 2.0), 3.6))
    ax = fig.add_subplot()
    x = np.arange(len(c.runs))
    for shift, (key, label) in ((-0.1, ("q_star", "flux")), (0.1, ("q_star_crossings",
                                                                   "seam crossings"))):
        values = [r.analysis.transport[key] for r in c.runs]
        errors = [r.analysis.transport[f"{key}_err"] for r in c.runs]
        ax.errorbar(x + shift, values, yerr=errors, fmt="o", capsize=3, label=f"q* ({label})")
    ref = c.runs[0].analysis.transport
    band = k * np.sqrt(2.0) * ref["q_star_err"]
    ax.axhspan(ref["q_star"] - band, ref["q_star"] + band, color="0.85", zorder=0,
               label=f"reference +- {k:g} sqrt(2) of its error")
    ax.set_xticks(x, [f"{r.label}\n{r.code}" for r in c.runs], fontsize=7)
    ax.set_ylabel("q*")
    ax.legend(fontsize=7)
    fig.subplots_adjust(left=0.15, right=0.97, bottom=0.22, top=0.95)
    return _save(fig, target)


def profiles(c, target: Path) -> list[Path]:
    """Each compared profile of every run against y/d, with its error bars."""
    shown = [q for q in PANELS if q in c.runs[0].analysis.profiles]
    fig = Figure(figsize=(2.6 * len(shown), 4.6))
    axes = fig.subplots(1, len(shown), sharey=True, squeeze=False)[0]
    for ax, q in zip(axes, shown):
        for r in c.runs:
            p = r.analysis.profiles
            ax.errorbar(p[q], p["y_over_d"], xerr=p[f"{q}_err"], fmt=".-", ms=3, lw=0.8,
                        elinewidth=0.6, label=f"{r.label} ({r.code})")
        ax.set_xlabel(LABELS.get(q, q), fontsize=8)
    axes[0].set_ylabel("y / d")
    axes[0].legend(fontsize=6)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.12, top=0.97, wspace=0.08)
    return _save(fig, target)


def draw(c, folder: Path) -> list[Path]:
    return transport(c, folder / "transport") + profiles(c, folder / "profiles")
