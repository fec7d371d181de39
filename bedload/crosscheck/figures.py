"""The cross-check's figures, one function per suite, drawn from its measured tables and
records with the exact curves beside them (PNG and SVG through Context.figure)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..analysis.figures import subplots
from ..stability import contact_duration, restitution

MARKERS = {"native": "o", "yade": "s", "liggghts": "^"}
COLOURS = {"native": "tab:blue", "yade": "tab:orange", "liggghts": "tab:green"}


def _style(code):
    return dict(marker=MARKERS.get(code, "x"), color=COLOURS.get(code, "k"), label=code)


def impacts(ctx, plan, outcomes, table: pd.DataFrame):
    """Force-time history of the normal impacts, restitution against zeta, and the
    oblique sweeps (e_t, rebound spin, rebound angle) against the exact sliding curves."""
    from . import impact_theory as th
    from .impacts import (batches, laws, measure, normal_force, oscillator, t_touch,
                          target_pair, threshold_or_none)
    names = [name for name, _, _ in batches(ctx.base)]
    main = names[0]
    if main in plan:
        scene, units, _ = plan[main]
        c = scene.contact
        fig, axes = subplots(1, 2, figsize=(10, 3.8))
        for ax, target in zip(axes, ("fixed", "pair")):
            k = next(i for i, u in enumerate(units) if u.test == "normal" and u.target == target)
            unit = units[k]
            m_star = target_pair(target, scene, scene.inertia).m_star
            omega, zeta, _ = oscillator(c.kn, c.eta_n, m_star)
            f_peak = th.peak_force(c.kn, c.eta_n, m_star, unit.vn)
            t_c = contact_duration(omega, zeta, "paper")
            tt = np.linspace(-0.05, 1.1, 600) * t_c
            for rule, ls in (("paper", "-"), ("clip", "--")):
                ax.plot(tt / t_c, normal_force(tt, c.kn, c.eta_n, m_star, unit.vn, rule,
                                               contact_duration(omega, zeta, rule)) / f_peak,
                        "k", ls=ls, lw=1, label=f"exact, {rule} rule")
            for code in ctx.codes:
                o = outcomes.get((main, code))
                if o is None or not o.finished:
                    continue
                m = measure(o.result, units)[k]
                if m is None:
                    continue
                t = m["times"] - t_touch(unit, scene)
                sel = slice(None, None, max(1, int(t_c / scene.time.dt / 40)))
                ax.plot(t[sel] / t_c, m["force"][sel] / f_peak, ls="none", ms=4, mfc="none",
                        **_style(code))
            ax.set_xlim(-0.05, 1.1)
            ax.set_xlabel("t / t_c")
            ax.set_ylabel("F_n / F_peak")
            ax.set_title(f"normal impact, {target} target (zeta = {zeta:.4f})", fontsize=9)
            ax.legend(fontsize=7)
        fig.tight_layout()
        ctx.figure(fig, "force_history")

    sweep = [r for r in ctx.records if r["suite"] == "impacts" and r["test"] == "restitution"
             and r["quantity"] == "restitution" and r["law"] == "own"]
    if sweep:
        fig, ax = subplots(figsize=(6, 4))
        z = np.linspace(0.0, 0.95, 200)
        for rule, ls in (("paper", "-"), ("clip", "--")):
            ax.plot(z, [restitution(v, rule) for v in z], "k", ls=ls, lw=1,
                    label=f"exact, {rule} rule")
        for code in ctx.codes:
            own = [r for r in sweep if r["code"] == code]
            for rule, fill in (("paper", "full"), ("clip", "none")):
                pts = [r for r in own if r["rule"] == rule]
                if pts:
                    style = _style(code)
                    style["label"] = f"{code}, {rule}"
                    ax.plot([r["zeta"] for r in pts], [r["value"] for r in pts], ls="none",
                            fillstyle=fill, **style)
        ax.set_xlabel("damping ratio zeta")
        ax.set_ylabel("restitution e")
        ax.legend(fontsize=7)
        fig.tight_layout()
        ctx.figure(fig, "restitution")

    for name in reversed(names):
        if name not in plan or table.empty:
            continue
        scene, units, _ = plan[name]
        d = scene.particles.diameter
        rows = table[(table["scene"] == name) & (table["test"] == "oblique")]
        if rows.empty:
            continue
        c = scene.contact
        fig, axes = subplots(1, 3, figsize=(13, 3.8))
        angles = np.linspace(1.0, 89.0, 300)
        k2_done = set()
        for code in ctx.codes:
            for law, rule, inertia in laws(code, scene)[:1]:
                pair = target_pair("fixed", scene, inertia)
                if round(pair.k2, 6) in k2_done:
                    continue
                k2_done.add(round(pair.k2, 6))
                e = restitution(oscillator(c.kn, c.eta_n, pair.m_star)[1], rule)
                threshold = threshold_or_none(pair, scene, e)
                if threshold is None:
                    continue  # no closed form (a gap of the suite)
                ok = np.tan(np.radians(angles)) >= threshold
                ex = [th.rebound(pair, math.cos(math.radians(a)), math.sin(math.radians(a)),
                                 0.0, 0.0, c.mu, e) for a in angles]
                et = np.array([x["vt"] / math.sin(math.radians(a)) for x, a in zip(ex, angles)])
                spin = np.array([0.5 * d * x["w_g"] / math.cos(math.radians(a))
                                 for x, a in zip(ex, angles)])
                ang = np.array([th.rebound_angle(x["slip"], x["vn"]) for x in ex])
                for ax, y in zip(axes, (et, spin, ang)):
                    ax.plot(angles[ok], y[ok], "k", lw=1,
                            ls="-" if pair.k2 > 0.5 else "--",
                            label=f"gross sliding, K^2 = {pair.k2:.2f}")
        for code in ctx.codes:
            r = rows[rows["code"] == code]
            if r.empty:
                continue
            angle = r["case"].str.removesuffix("deg").astype(float)
            axes[0].plot(angle, r["vt1"] / r["vt0"], ls="none", mfc="none", **_style(code))
            axes[1].plot(angle, 0.5 * d * r["w_g1"] / r["vn0"], ls="none", mfc="none",
                         **_style(code))
            axes[2].plot(angle, np.degrees(np.arctan2(r["slip1"], r["vn1"])), ls="none",
                         mfc="none", **_style(code))
        for ax, label in zip(axes, ("tangential restitution e_t = v_t'/v_t",
                                    "rebound spin R w' / v_n",
                                    "rebound angle of the contact point (deg)")):
            ax.set_xlabel("incident angle (deg)")
            ax.set_ylabel(label)
            ax.legend(fontsize=7)
        fig.suptitle(f"oblique impacts onto a fixed grain, |v| = const, mu = {c.mu:g}",
                     fontsize=10)
        fig.tight_layout()
        ctx.figure(fig, f"oblique_mu{c.mu:g}")


def packing(ctx, plan, energies):
    """Kinetic energy and top speed of the loose grains against time, every code, one
    panel per law."""
    from ..constants import REST_SPEED
    fig, axes = subplots(2, len(plan), figsize=(6 * len(plan), 6), squeeze=False,
                         sharex=True)
    for col, name in enumerate(plan):
        for code in ctx.codes:
            e = energies.get((name, code))
            if e is None:
                continue
            style = dict(color=COLOURS.get(code, "k"), label=code, lw=1)
            axes[0, col].semilogy(e["t"], e["ke"].clip(lower=1e-30), **style)
            axes[1, col].semilogy(e["t"], e["vmax"].clip(lower=1e-16), **style)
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


def contact_forces(ctx, plan, forces, planes: pd.DataFrame):
    """The distribution of contact normal forces per code, and the force through each
    plane against the weight above it."""
    fig, axes = subplots(2, len(plan), figsize=(6 * len(plan), 7), squeeze=False)
    for col, name in enumerate(plan):
        ax = axes[0, col]
        series = [(c, forces[name, c]) for c in ctx.codes if (name, c) in forces]
        if series:
            top = max(s.max() for _, s in series)
            bins = np.linspace(0.0, top * 1.02, 30)
            for code, s in series:
                ax.hist(s, bins=bins, histtype="step", color=COLOURS.get(code, "k"),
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
                        **_style(code))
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
                            lw=0.8, capsize=2, **_style(code))
                ax.set_xlabel(label)
        row[0].set_ylabel(f"y/d ({law})")
        row[0].legend(fontsize=8)
    fig.tight_layout()
    ctx.figure(fig, "sheared_profiles")


def forcing(ctx, plan, paths, closed_forms):
    """Suite 6: each free grain's velocity against time in every code, with the closed
    form where there is one (`closed_forms`: {case: function of t})."""
    if not paths:
        return
    fig, axes = subplots(1, len(plan), figsize=(5 * len(plan), 3.6), squeeze=False)
    for ax, name in zip(axes[0], plan):
        column = "vy" if name == "settling" else "vx"
        for code in ctx.codes:
            p = paths.get((name, code))
            if p is None:
                continue
            sign = -1.0 if name == "settling" else 1.0
            ax.plot(p["t"], sign * p[column], lw=0, ms=2, **_style(code))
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
