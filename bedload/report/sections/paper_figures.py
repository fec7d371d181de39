"""The paper's figures 2-11 (Fig. 8 is the transport section's) for every case that ran,
every code side by side, with the statistical errors of the analysis as error bars.
Figs. 2 and 3 are drawn from the runs' frames by bedload.analysis.figures; the others
read `bedload analyze`'s profiles.csv, collisions.csv and modes.csv."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...analysis import figures as run_figures
from ..cases import case_of, groups, label, longest, variant_of
from ..figures import draw, embed, ordered, panels, style
from ..page import Missing, Section, Text
from . import transport

ANCHOR = "paper-figures"
TITLE = "The paper's figures 2-11"
# (figure, what it shows, table, [(column, label)], axis label)
PROFILES = (
    ("Fig. 4", "existence probability of each moving mode", "profiles",
     [("p_suspension", "suspension"), ("p_transition", "transition"),
      ("p_saltation", "saltation"), ("p_sheetflow", "sheet flow")], "probability"),
    ("Fig. 5", "number density of grain centres", "profiles",
     [("number_density", "n")], "n (grain centres per d^2)"),
    ("Fig. 5", "solid area fraction", "profiles", [("solid_fraction", "solid fraction")],
     "solid fraction"),
    ("Fig. 6", "mean particle velocity beside the fluid's", "profiles",
     [("up_over_ustar", "u_p/u*"), ("U_over_ustar", "U/u*")], "velocity / u*"),
    ("Fig. 9", "mean drag force", "profiles", [("fdx_mean", "F_dx"), ("fdy_mean", "F_dy")],
     "mean drag (N)"),
    ("Fig. 10", "standard deviation of the drag force",
     "profiles", [("fdx_std", "sigma_Fdx"), ("fdy_std", "sigma_Fdy")], "drag spread (N)"),
    ("Fig. 11", "collision frequency", "collisions",
     [("collision_frequency", "collisions")], "collisions per grain per s"),
    ("Fig. 11", "mean free path between collisions", "collisions",
     [("free_path_over_d", "free path")], "free path / d"),
)
LINES = ("-", "--", "-.", ":")


def paper_runs(inputs) -> dict:
    """{case: runs} of the bed runs of the paper's cases (no variant), by tau*: of each
    code the seeds of the setting that averaged longest (cases.longest)."""
    runs = [r for r in inputs.runs if not r.scene.explicit and not variant_of(r.scene)]
    chosen = [r for g in groups(runs, lambda r: (case_of(r.scene), r.code)).values()
              for r in longest(g)]
    return groups(chosen, lambda r: case_of(r.scene))


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "Figs. 2 and 3 from the frames of one run per case and code; Figs. 4-7 "
                      "and 9-11 from the analysis, in y/d from the flow origin, seeds "
                      "averaged, with the block-averaged standard errors as error bars. Of "
                      "each case and code, the runs of the setting (dt, packing, duration) "
                      f"that averaged longest. Fig. 8 is in {transport.TITLE}.")
    cases = paper_runs(inputs)
    if not cases:
        return section.add(Missing("runs of the paper's cases (bed scenes)",
                                   "bedload sweep --out DIR  (or bedload run "
                                   "paper_tau1.50.toml --out DIR)"))
    section.add(*_snapshots(cases))
    for spec in PROFILES:
        section.add(_profile_figure(cases, *spec))
    section.add(_thickness(cases))
    return section


def _drawable(run) -> bool:
    return run.meta.get("status") == "finished" and run.meta.get("steps", 0) > 0


def _snapshots(cases) -> list:
    blocks = []
    for case, runs in cases.items():
        for code, of_code in groups(runs, lambda r: r.code).items():
            run = next((r for r in of_code if _drawable(r)), None)
            if run is None:
                blocks.append(Text(f"{case}, {code}: no finished run to draw"))
                continue
            result = run.result()
            blocks.append(draw(run_figures.snapshots, result,
                               caption=f"Fig. 2, {case}, {code} ({label(run.dir)}): snapshots"))
            blocks.append(draw(run_figures.trajectories, result,
                               caption=f"Fig. 3, {case}, {code} ({label(run.dir)}): trajectories"))
    return blocks


def seed_profile(tables, column: str) -> pd.DataFrame:
    """One profile from several seeds: mean per bin, error sqrt(sum err^2) / n."""
    err = f"{column}_err"
    parts = [t[["y_over_d", column] + ([err] if err in t else [])] for t in tables]
    both = pd.concat(parts, ignore_index=True)
    if err not in both:
        both[err] = np.nan
    both["y_over_d"] = both["y_over_d"].round(9)
    g = both.groupby("y_over_d")
    return pd.DataFrame({"value": g[column].mean(),
                         "err": np.sqrt(g[err].apply(lambda e: np.nansum(e**2))) / g.size()}
                        ).reset_index()


def _profile_figure(cases, figure, what, table, columns, axis):
    names = [c for c, _ in columns]
    have = {case: [r for r in runs if _table(r, table) is not None
                   and any(c in _table(r, table) for c in names)]
            for case, runs in cases.items()}
    have = {case: runs for case, runs in have.items() if runs}
    if not have:
        return Missing(f"{figure}, {what}: the columns {', '.join(names)} of {table}.csv",
                       "bedload analyze RUN_DIR  (or bedload sweep --out DIR)")
    fig, axes = panels(len(have), width=3.0, height=4.2, sharey=True)
    for ax, (case, runs) in zip(axes, have.items()):
        for code, of_code in groups(runs, lambda r: r.code).items():
            tables = [_table(r, table) for r in of_code]
            for (column, label), ls in zip(columns, LINES):
                if not all(column in t for t in tables):
                    continue
                p = seed_profile(tables, column)
                st = style(code)
                ax.errorbar(p["value"], p["y_over_d"], xerr=p["err"], color=st["color"],
                            ls=ls, lw=1.0, elinewidth=0.6, capsize=0,
                            label=f"{code}: {label}" + (f" ({len(tables)} seeds)"
                                                        if len(tables) > 1 else ""))
        ax.axhline(0.0, color="k", lw=0.5, ls=":")
        ax.set(title=case, xlabel=axis)
        ax.legend(fontsize=6)
    axes[0].set_ylabel("y/d")
    return embed(fig, f"{figure}: {what} against y/d, codes side by side")


def _table(run, name):
    return getattr(run.analysis, name, None) if run.analysis else None


def _thickness(cases):
    rows = []
    for case, runs in cases.items():
        for run in runs:
            modes = _table(run, "modes")
            if modes is not None:
                rows.append(modes.assign(tau=run.scene.fluid.shields, code=run.code))
    if not rows:
        return Missing("Fig. 7, moving-layer thickness: modes.csv of the analysed cases",
                       "bedload analyze RUN_DIR  (or bedload sweep --out DIR)")
    t = pd.concat(rows, ignore_index=True)
    if "thickness_over_d_err" not in t:
        t["thickness_over_d_err"] = np.nan
    codes = ordered(t["code"])
    fig, axes = panels(len(codes), width=3.8, height=3.4, sharey=True)
    for ax, code in zip(axes, codes):
        for (mode, definition), g in t[t["code"] == code].groupby(["mode", "definition"]):
            g = g.groupby("tau").agg(v=("thickness_over_d", "mean"),
                                     e=("thickness_over_d_err",
                                        lambda e: np.sqrt(np.nansum(e**2)) / len(e)))
            ax.errorbar(g.index, g["v"], yerr=g["e"], marker=style(code)["marker"], ms=4,
                        ls="-" if definition == "whole" else "--", label=f"{mode} ({definition})")
        ax.set(xscale="log", xlabel="tau*", title=code)
        ax.legend(fontsize=6)
    axes[0].set_ylabel("thickness / d")
    return embed(fig, "Fig. 7: thickness of the moving layers against tau*, whole (solid) "
                      "and pure (dashed) definitions")
