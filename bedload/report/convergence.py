"""The convergence study in the transport section: q* against the periodic width and
against the bed's depth (convergence.csv of the convergence stage), the recommended
domain, and whether the sheared layer reaches the fixed row
(bedload.analysis.convergence)."""

from __future__ import annotations

from ..analysis.convergence import AGREE, TARGET, depth_effect, recommended_width
from .figures import embed, panels
from .page import Cell, Missing, Table, Text, num, pm

COMMAND = "bedload validate --only convergence"


def blocks(inputs) -> list:
    table = inputs.convergence
    if table is None or not len(table):
        return [Missing("q* against the domain's width and the bed's depth (convergence.csv)",
                        COMMAND)]
    width, depth = (table[table["study"] == s] for s in ("width", "depth"))
    out = [_figure(width, depth), Table(
        ["study", "case", "columns", "layers", "seeds", "q*", "error / q*",
         "lowest layer u_p / u*", "stationarity"],
        [[r.study, r.case, int(r.columns), int(r.layers), int(r.seeds),
          pm(r.q_star, r.q_star_err),
          Cell(f"{num(100 * r.rel_err, 2)} %", "pass" if r.err_ok else "fail"),
          pm(r.u_bottom_over_ustar, r.u_bottom_over_ustar_err),
          f"seeds {r.non_stationary_seeds} drift" if str(r.non_stationary_seeds).strip()
          else "steady"] for r in table.itertuples()],
        f"q* of each setting (the seeds' mean and its error; the error against the study's "
        f"{100 * TARGET:g} % target), and the mean speed of the lowest loose layer")]
    if len(width):
        found = recommended_width(width)
        out.append(Table(["case", "widest (columns)", "q* there", "recommended (columns)"],
                         [[r.case, r.widest, pm(r.q_star_widest, r.q_star_widest_err),
                           r.recommended] for r in found.itertuples()],
                         f"The narrowest width whose q*, and every wider one's, agrees with "
                         f"the widest's within {AGREE:g} combined errors"))
        out.append(Text(f"Recommended domain: {int(found['recommended'].max())} columns "
                        f"(the widest of the cases' recommendations; the paper's is 5)."))
    if len(depth):
        effect = depth_effect(depth)
        out.append(Table(["case", "layers", "q* change, deepest - shallowest",
                          "the sheared layer reaches the fixed row",
                          "lowest layer u_p / u* (shallowest)"],
                         [[r.case, f"{r.layers_low} -> {r.layers_deep}",
                           pm(r.change, r.change_err),
                           Cell("yes" if r.reaches_fixed_row else "no",
                                "warn" if r.reaches_fixed_row else "pass"),
                           num(r.u_bottom_over_ustar, 2)] for r in effect.itertuples()],
                         f"The bed's depth: the sheared layer reaches the fixed row where a "
                         f"deeper bed changes q* by more than {AGREE:g} combined errors"))
    return out


def _figure(width, depth):
    fig, axes = panels(2, width=3.4, height=3.2)
    for ax, g, key, label in ((axes[0], width, "columns", "periodic width (columns)"),
                              (axes[1], depth, "layers", "bed depth (layers)")):
        for case, of_case in g.groupby("case", sort=False):
            of_case = of_case.sort_values(key)
            ax.errorbar(of_case[key], of_case["q_star"] / of_case["q_star"].iloc[-1],
                        yerr=of_case["q_star_err"] / of_case["q_star"].iloc[-1], marker="o",
                        ms=4, capsize=3, label=case)
        ax.set(xlabel=label, ylabel="q* / q* of the last setting")
        if len(g):
            ax.legend(fontsize=6)
    axes[0].set_xscale("log", base=2)
    return embed(fig, "q* against the width (the bed as deep) and against the depth (at the "
                      "paper's width), over q* of the widest or deepest setting")
