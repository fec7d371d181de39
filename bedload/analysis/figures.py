"""Figures of a run: snapshots (the paper's Fig. 2), trajectories (Fig. 3) and the
kinetic energy of the packing stage. Elevations in y/d from the flow origin."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from ..results import Result  # noqa: E402


def snapshots(result: Result, path: Path, times=None, count: int = 4) -> Path:
    f = result.frames
    d = result.scene.particles.diameter
    width = result.scene.width / d
    all_t = np.sort(f["t"].unique())
    if times is None:
        sheared = all_t[all_t >= 0.0]
        times = sheared[np.linspace(0, sheared.size - 1, count).astype(int)]
    fig, axes = plt.subplots(1, len(times), figsize=(2.2 * len(times), 6), sharey=True)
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
    fig.suptitle(f"snapshots, tau* = {result.scene.fluid.shields:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def trajectories(result: Result, path: Path, count: int = 5) -> Path:
    f = result.frames
    d = result.scene.particles.diameter
    f = f[(f["t"] >= 0.0) & ~f["fixed"]]
    travel = f.groupby("id")["x_unwrapped"].agg(lambda s: s.iloc[-1] - s.iloc[0])
    ids = travel.sort_values(ascending=False).index[:count]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for i in ids:
        g = f[f["id"] == i].sort_values("t")
        ax.plot(g["x_unwrapped"] / d, g["y"] / d, lw=0.8, label=f"grain {i}")
    ax.axhline(0.0, color="k", lw=0.5, ls="--")
    ax.set_xlabel("x/d (unwrapped)")
    ax.set_ylabel("y/d")
    ax.set_title(f"trajectories of the {len(ids)} farthest travellers, "
                 f"tau* = {result.scene.fluid.shields:g}")
    ax.legend(fontsize=7, ncol=len(ids))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def packing_energy(result: Result, path: Path) -> Path:
    e = result.energy
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.semilogy(e["t"], e["ke"].clip(lower=1e-20), label="kinetic energy (J)")
    ax.semilogy(e["t"], e["vmax"].clip(lower=1e-12), label="max speed (m/s)")
    ax.axvline(0.0, color="k", lw=0.5, ls="--")
    ax.set_xlabel("t (s); packing for t < 0")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
