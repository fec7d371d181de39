"""Measured data: Frey's (2014) flume runs (bedload.frey2014) against the profiles measured
in them, as the measured stage wrote them (measured.csv, measured_profiles.csv): Q* of
each code against the data's, the RMS differences of phi(z) and u_p(z) in the bed-load
layer, the moving layer and the bed surface, the profiles themselves, and Q* against the
periodic length; the same for the one-way model with the paper's log law."""

from __future__ import annotations

import pandas as pd

from ...analysis.measured import seed_summary
from ..figures import embed, panels, style
from ..page import Missing, Section, Table, Text, num, pm

ANCHOR = "measured"
TITLE = "Measured data"
LENGTH = "length-"  # the periodic length study's sweeps: length-N
COMMAND = "bedload validate --only measured"
ONE_WAY = "one-way"  # the runs with the paper's log law, drawn dashed beside the coupled ones


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "Frey's (2014) quasi-2-D flume runs EXP6 and EXP14 (6 mm glass beads in "
                      "a channel 6.5 mm wide on a slope of 0.1 rad; the profiles as Maurin et "
                      "al. 2015 compare with them) run as the scenes frey2014_exp6 and "
                      "frey2014_exp14, nothing tuned to the data, and compared with the "
                      "measured solid fraction and particle velocity on the data's heights "
                      "(measured.csv and measured_profiles.csv of the measured stage; "
                      "docs/measured.md gives every definition).")
    if inputs.measured is None or not len(inputs.measured):
        return section.add(Missing("the flume runs against their data (measured.csv)",
                                   COMMAND))
    summary = seed_summary(inputs.measured)
    runs = summary[~summary["sweep"].str.startswith(LENGTH)]
    section.add(_table(runs), *_profiles(runs, inputs.measured_profiles), *_lengths(summary))
    if not (runs["coupling"] == ONE_WAY).any():
        section.add(Missing("the one-way model with the paper's log law on these scenes "
                            "(the measured stage's one_way)", COMMAND))
    return section


def _table(runs) -> Table:
    rows = [[r.data, r.code, r.coupling, r.columns, r.seeds, pm(r.q_star_run, r.q_star_run_err),
             pm(r.q_star_run_all, r.q_star_run_all_err), num(r.q_star_data, 3),
             num(r.q_star_run / r.q_star_data, 3) if r.q_star_data else "",
             num(r.rms_phi, 2), num(r.rms_u_p_m_per_s, 2),
             f"{num(r.moving_layer_run_d, 3)} ({num(r.moving_layer_data_d, 3)})",
             f"{num(r.bed_surface_run_d, 3)} ({num(r.bed_surface_data_d, 3)})"]
            for r in runs.itertuples()]
    return Table(["data", "code", "coupling", "length (d)", "seeds", "Q* on the data's heights",
                  "Q* of every grain", "Q* measured", "ratio", "RMS phi",
                  "RMS u_p (m/s)", "moving layer d (data)", "bed surface d (data)"], rows,
                 "Each flume run against its data: Q* (seeds' mean and error), the RMS "
                 "differences inside the data's bed-load layer, the moving layer's depth and "
                 "the bed surface (heights above the fixed beads' centre plane); the "
                 "one-way rows carry the paper's log law down the slope in place of the "
                 "fluid column")


def _profiles(runs, profiles) -> list:
    if profiles is None or not len(profiles):
        return [Missing("the runs' profiles on the data's heights (measured_profiles.csv)",
                        COMMAND)]
    blocks = []
    for data, of_data in runs.groupby("data", sort=False):
        fig, (a, b) = panels(2, width=3.6, height=4.2, sharey=True)
        measured = profiles[(profiles["data"] == data)]
        first = measured[measured["sweep"] == of_data["sweep"].iloc[0]]
        once = first[first["seed"] == first["seed"].min()]
        a.plot(once["phi_data"], once["z_over_d"], "ko", ms=3, mfc="none", label="measured")
        b.plot(once["u_p_data_m_per_s"], once["z_over_d"], "ko", ms=3, mfc="none",
               label="measured")
        of_runs = measured[measured["sweep"].isin(of_data["sweep"])]
        for (code, coupling), of_code in of_runs.groupby(["code", "coupling"], sort=False):
            line = dict(color=style(code)["color"], lw=0.8, alpha=0.7,
                        ls="--" if coupling == ONE_WAY else "-")
            for seed, run in of_code.groupby("seed", sort=False):
                label = f"{code}, {coupling}" if seed == of_code["seed"].min() else None
                a.plot(run["phi_run"], run["z_over_d"], label=label, **line)
                b.plot(run["u_p_run_m_per_s"], run["z_over_d"], label=label, **line)
        a.set(xlabel="solid fraction phi", ylabel="z / d above the fixed beads' centres")
        b.set(xlabel="particle velocity u_p (m/s)")
        b.legend(fontsize=7, loc="lower right")
        blocks.append(embed(fig, f"{data}: the measured profiles (circles) and each seed's "
                                 "run on the data's heights (dashed: one-way)"))
    return blocks


def _lengths(summary) -> list:
    """Q* against the periodic length: the length-N sweeps and the shipped run of the
    same data and code (its own length)."""
    others = summary[summary["sweep"].str.startswith(LENGTH)]
    shipped = summary[summary["sweep"].isin(others["data"]) & summary["code"].isin(others["code"])
                      & ~summary["columns"].isin(others["columns"])]
    study = pd.concat([others, shipped]).sort_values("columns") if len(others) else others
    if not len(study):
        return [Missing("Q* against the periodic length (the length-N sweeps)", COMMAND)]
    fig, (ax,) = panels(1, width=5.0, height=3.6)
    ax.errorbar(study["columns"], study["q_star_run"], yerr=study["q_star_run_err"],
                fmt="o-", color=style(study["code"].iloc[0])["color"], capsize=3,
                label=f"{study['code'].iloc[0]}, {study['data'].iloc[0]}")
    ax.axhline(study["q_star_data"].iloc[0], color="k", ls="--", lw=0.8, label="measured")
    ax.set(xscale="log", xlabel="periodic length (d)", ylabel="Q* on the data's heights")
    ax.legend(fontsize=7)
    rows = [[r.columns, r.seeds, pm(r.q_star_run, r.q_star_run_err),
             pm(r.q_star_run_all, r.q_star_run_all_err)] for r in study.itertuples()]
    return [embed(fig, "Q* against the periodic length, the bed as thick (grains per d of "
                       "length) at every length"),
            Table(["length (d)", "seeds", "Q* on the data's heights", "Q* of every grain"],
                  rows, "The periodic length study")]
