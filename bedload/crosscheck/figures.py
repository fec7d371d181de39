"""The cross-check's figures, one function per suite, drawn from its measured tables and
records with the exact curves beside them (PNG and SVG through Context.figure). The
impacts suite draws its own, from its impacts and their measurement, in its module."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..analysis.figures import subplots
from ..engines import style


def code_style(code):
    """The marker, colour (bedload.engines.style) and label of `code`."""
    return dict(style(code), label=code)


def packing(ctx, planned_scenes, energies):
    """Kinetic energy and top speed of the loose grains against time, every code, one
    panel per law."""
    from ..constants import REST_SPEED
    n = len(planned_scenes)
    fig, axes = subplots(2, n, figsize=(6 * n, 6), squeeze=False,
                         sharex=True)
    for col, name in enumerate(planned_scenes):
        for code in ctx.codes:
            e = energies.get((name, code))
            if e is None:
                continue
            line = dict(color=style(code)["color"], label=code, lw=1)
            axes[0, col].semilogy(e["t"], e["ke"].clip(lower=1e-30), **line)
            axes[1, col].semilogy(e["t"], e["vmax"].clip(lower=1e-16), **line)
        axes[1, col].axhline(REST_SPEED, color="k", ls=":", lw=0.8, label="rest speed")
        axes[0, col].set_title(name, fontsize=9)
        axes[0, col].set_ylabel("kinetic energy (J)")
        axes[1, col].set_ylabel("max speed (m/s)")
        axes[1, col].set_xlabel("t (s); packing for t < 0, quiet after")
        for ax in axes[:, col]:
            ax.axvline(0.0, color="k", lw=0.5, ls="--")
            ax.legend(fontsize=7)
    fig.tight_layout()
    ctx.figure(fig, "energy")


def contact_forces(ctx, planned_scenes, forces, planes: pd.DataFrame):
    """The distribution of contact normal forces per code, and the force through each
    plane against the weight above it."""
    n = len(planned_scenes)
    fig, axes = subplots(2, n, figsize=(6 * n, 7), squeeze=False)
    for col, name in enumerate(planned_scenes):
        ax = axes[0, col]
        series = [(c, forces[name, c]) for c in ctx.codes if (name, c) in forces]
        if series:
            top = max(s.max() for _, s in series)
            bins = np.linspace(0.0, top * 1.02, 30)
            for code, s in series:
                ax.hist(s, bins=bins, histtype="step", color=style(code)["color"],
                        label=f"{code} ({s.size} contacts)")
        ax.set_xlabel("time-averaged contact normal force (N)")
        ax.set_ylabel("contacts")
        ax.set_title(name, fontsize=9)
        ax.legend(fontsize=7)
        ax = axes[1, col]
        for code in ctx.codes:
            p = planes[(planes["scene"] == name) & (planes["code"] == code)] \
                if len(planes) else planes
            if len(p):
                ax.plot(p["plane"], p["force"] / p["weight_above"], ls="none", mfc="none",
                        **code_style(code))
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xlabel("plane above row k (0: the fixed row)")
        ax.set_ylabel("force through the plane / weight above")
        ax.legend(fontsize=7)
    fig.tight_layout()
    ctx.figure(fig, "contact_forces")


def stiffness(ctx, cells: pd.DataFrame, boundary: pd.DataFrame | None = None):
    """The map of each code: its columns (mode, damping ratio, inertia) across, dt /
    dt_crit up; what the run did (colour) and whether bedload check predicted it (hollow:
    the check disagrees), and the observed limit of the bisection (black bar) against the
    predicted one, dt = dt_crit."""
    grid = cells[cells["fraction"].notna()] if len(cells) else cells
    if grid.empty:
        return
    colour = {"stable": "tab:green", "inaccurate": "tab:orange", "blew-up": "tab:red",
              "timed-out": "0.6", "failed": "k", "refused": "0.8"}
    names = list(dict.fromkeys(grid["column"]))
    where = {n: k for k, n in enumerate(names)}
    codes = [c for c in ctx.codes if c in set(grid["code"])]
    fig, axes = subplots(1, len(codes), figsize=(1.0 + 0.7 * len(names) * len(codes)
                                                 + 1.5 * len(codes), 4.5),
                         squeeze=False, sharey=True)
    for ax, code in zip(axes[0], codes):
        g = grid[grid["code"] == code]
        x = g["column"].map(where)
        for observed in g["observed"].unique():
            pick = g["observed"] == observed
            agree = g["agreement"] == "agree"
            ax.scatter(x[pick & agree], g.loc[pick & agree, "dt_over_crit"], s=90,
                       color=colour.get(observed, "k"), label=observed, marker="s")
            ax.scatter(x[pick & ~agree], g.loc[pick & ~agree, "dt_over_crit"], s=90,
                       facecolors="none", edgecolors=colour.get(observed, "k"), marker="s",
                       label=f"{observed}, check disagrees")
        if boundary is not None and len(boundary):
            b = boundary[(boundary["code"] == code) & boundary["column"].isin(names)]
            ax.scatter(b["column"].map(where), b["ratio"], marker="_", s=400, color="k",
                       label="observed limit (bisection)")
        ax.axhline(1.0, color="k", lw=0.8, ls="--", label="dt = dt_crit (bedload check)")
        ax.set_yscale("log")
        ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
        ax.set_title(code, fontsize=9)
        ax.legend(fontsize=6)
    axes[0, 0].set_ylabel("dt / dt_crit")
    fig.tight_layout()
    ctx.figure(fig, "stiffness_map")


def sheared(ctx, analyses):
    """Suite 4: the number density and the mean particle velocity of each code against
    y/d, with their errors, one row of panels per law."""
    laws = sorted({name for name, _ in analyses
                   if name not in ("model-no-caps", "engine-equivalent-disk")})
    if not laws:
        return
    fig, axes = subplots(len(laws), 2, figsize=(10, 4 * len(laws)), squeeze=False)
    for row, law in zip(axes, laws):
        for code in ctx.codes:
            a = analyses.get((law, code))
            if a is None:
                continue
            p = a.profiles
            for ax, column, label in ((row[0], "number_density", "n d^2"),
                                      (row[1], "up_over_ustar", "u_p / u*")):
                ax.errorbar(p[column], p["y_over_d"], xerr=p[f"{column}_err"], ms=3,
                            lw=0.8, capsize=2, **code_style(code))
                ax.set_xlabel(label)
        row[0].set_ylabel(f"y/d ({law})")
        row[0].legend(fontsize=8)
    fig.tight_layout()
    ctx.figure(fig, "sheared_profiles")


def forcing(ctx, planned_scenes, paths, closed_forms):
    """Suite 6: each free grain's velocity against time in every code, with the closed
    form where there is one (`closed_forms`: {case: function of t})."""
    if not paths:
        return
    n = len(planned_scenes)
    fig, axes = subplots(1, n, figsize=(5 * n, 3.6), squeeze=False)
    for ax, name in zip(axes[0], planned_scenes):
        column = "vy" if name == "settling" else "vx"
        for code in ctx.codes:
            p = paths.get((name, code))
            if p is None:
                continue
            sign = -1.0 if name == "settling" else 1.0
            ax.plot(p["t"], sign * p[column], lw=0, ms=2, **code_style(code))
        if name in closed_forms:
            t = np.linspace(0.0, max(p["t"].max() for (n, _), p in paths.items()
                                     if n == name), 200)
            ax.plot(t, [closed_forms[name](x) for x in t], "k-", lw=0.8, label="closed form")
        ax.set_title(name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("settling velocity (m/s)" if name == "settling" else "u_p (m/s)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    ctx.figure(fig, "forcing")
