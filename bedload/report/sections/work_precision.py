"""Section 4, error against run time. For each quantity with a known answer the error
against the closed form as dt changes, against the wall time of the run, every code on
one log-log plot with its observed order (work_precision.csv); for the statistical
quantities (q*, profiles) the standard error against simulated duration and wall time
(transport.json and profiles.csv of analysed runs)."""

from __future__ import annotations

import math

import numpy as np

from ..cases import case_of, groups
from ..figures import at_least_a_decade, embed, ordered, panels, style
from ..page import Cell, Check, Missing, Section, Table, num
from ..work_precision import observed_order

ANCHOR = "work-precision"
GUIDES = (1, 2)  # orders of the guide lines: error ~ (wall time)^-p when wall ~ 1/dt


def build(inputs) -> Section:
    section = Section(ANCHOR, "Error against run time",
                      "Known answers: the relative error against the closed form at each dt, "
                      "against the wall time of the run, with the order observed from the "
                      "slope of log(error) against log(dt); the wall time is the whole run's "
                      "(an engine's start-up included). Statistical answers: the standard "
                      "error of q* and of the profiles against the simulated duration and "
                      "the wall time.")
    wp = inputs.work_precision
    if wp is None:
        section.add(Missing("the work-precision table (work_precision.csv)",
                            "bedload validate --only work-precision"))
    else:
        section.add(*_known_answers(wp))
    section.add(*_statistical(inputs))
    return section


def _ok(wp):
    return wp[(wp["status"] == "ok") & np.isfinite(wp["error"]) & (wp["error"] > 0)]


def _known_answers(wp) -> list:
    blocks, rows = [], []
    ok = _ok(wp)
    quantities = list(dict.fromkeys(wp["quantity"]))
    for quantity in quantities:
        q = ok[ok["quantity"] == quantity]
        if q.empty:
            continue
        fig, (ax,) = panels(1, width=5.4, height=3.8)
        for code in ordered(q["code"]):
            g = q[q["code"] == code].sort_values("dt")
            order = observed_order(g["dt"], g["error"])
            ax.loglog(g["wall_s"], g["error"], label=f"{code} (order {order:.2f})", ms=6,
                      **style(code))
        _guides(ax, q)
        at_least_a_decade(ax)
        ax.set(xlabel="wall time of the run (s)", ylabel="relative error",
               title=quantity)
        ax.legend(fontsize=7)
        setup = _first(q, "setup")
        blocks.append(embed(fig, f"{quantity}{f' ({setup})' if setup else ''}: error against "
                                 f"{_first(q, 'reference') or 'the closed form'} as dt changes, "
                                 f"against the run's wall time; dotted: error ~ (wall "
                                 f"time)^-1 and ^-2"))
    for (quantity, code), g in groups(list(wp.itertuples()),
                                      lambda r: (r.quantity, r.code)).items():
        good = [r for r in g if r.status == "ok"]
        if not good:
            rows.append([quantity, code, "", "", "", "", "", Cell(g[0].status, "warn")])
            continue
        finest = min(good, key=lambda r: r.dt)
        order = observed_order([r.dt for r in good], [r.error for r in good])
        rows.append([quantity, code, f"{num(min(r.dt for r in good))} .. "
                     f"{num(max(r.dt for r in good))}", num(finest.error, 3), num(order, 3),
                     num(finest.tolerance), num(finest.wall_s, 3),
                     Cell("ok" if len(good) == len(g) else
                          "; ".join(sorted({r.status for r in g if r.status != 'ok'})),
                          "pass" if len(good) == len(g) else "warn")])
    blocks.append(Table(["quantity", "code", "dt (s)", "error at the finest dt",
                         "observed order", "tolerance", "wall (s) at the finest dt", "runs"],
                        rows, "Known answers: the finest dt of each code, and the order "
                              "over all of its dt"))
    return blocks


def _first(table, column: str) -> str:
    """The first entry of an optional column of work_precision.csv, or ''."""
    if column not in table or table[column].isna().all():
        return ""
    return str(table[column].dropna().iloc[0])


def _guides(ax, q):
    """Dotted lines of slope -1 and -2 through the middle of the points, across the
    plot (whose limits they leave as they are)."""
    x0 = float(np.exp(np.log(q["wall_s"]).mean()))
    y0 = float(np.exp(np.log(q["error"]).mean()))
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    span = np.geomspace(*xlim, 20)
    for p in GUIDES:
        ax.loglog(span, y0 * (span / x0) ** -p, color="0.5", ls=":", lw=0.9)
        x_label = min(xlim[1], x0 * (ylim[0] / y0) ** (-1.0 / p))
        ax.annotate(f"slope -{p}", (x_label, y0 * (x_label / x0) ** -p), fontsize=7,
                    color="0.4", ha="right", va="bottom")
    ax.set(xlim=xlim, ylim=ylim)


def _statistical(inputs) -> list:
    analysed = [r for r in inputs.runs if r.analysis and r.analysis.transport]
    if not analysed:
        return [Missing("the standard error of q* and of the profiles against duration "
                        "(transport.json and profiles.csv of analysed runs of several "
                        "durations)", "bedload sweep --out DIR  (or bedload analyze RUN_DIR)")]
    fig, axes = panels(2, width=4.2, height=3.4)
    rows = []
    cases = list(dict.fromkeys(case_of(r.scene) for r in analysed))
    for (case, code), runs in groups(analysed, lambda r: (case_of(r.scene), r.code)).items():
        points = sorted((r.analysis.transport["t_to"] - r.analysis.transport["t_from"],
                         r.meta.get("wall_time_s") or math.nan,
                         r.analysis.transport["q_star_err"], r) for r in runs)
        for ax, column in zip(axes, (0, 1)):
            ax.loglog([p[column] for p in points], [p[2] for p in points], ms=5,
                      marker=style(code)["marker"], color=f"C{cases.index(case) % 10}",
                      label=f"{case}, {code}")
        for span, wall, err, run in points:
            t = run.analysis.transport
            rows.append([run.dir.name, case, code, num(span), num(wall, 3), num(t["q_star"]),
                         num(err, 3), num(t["block_s"], 3),
                         num(_profile_error(run.analysis.profiles), 3)])
    for ax, label in zip(axes, ("simulated duration averaged (s)", "wall time of the run (s)")):
        _half_guide(ax)
        at_least_a_decade(ax)
        ax.set(xlabel=label, ylabel="standard error of q*")
    axes[0].legend(fontsize=6)
    return [embed(fig, "Standard error of q* (block averages) against the averaged duration "
                       "and against the wall time, each case and code; dotted: error ~ "
                       "T^-1/2"),
            Table(["run", "case", "code", "averaged (s)", "wall (s)", "q*", "error of q*",
                   "block (s)", "median error of u_p/u*"], rows,
                  "Statistical errors of the analysed runs")]


def _half_guide(ax):
    """A dotted line of slope -1/2 through the middle of the points, across the plot."""
    lines = ax.get_lines()
    if not lines:
        return
    x = np.concatenate([line.get_xdata() for line in lines]).astype(float)
    y = np.concatenate([line.get_ydata() for line in lines]).astype(float)
    x0, y0 = float(np.exp(np.log(x).mean())), float(np.exp(np.log(y).mean()))
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    span = np.geomspace(*xlim, 20)
    ax.loglog(span, y0 * (span / x0) ** -0.5, color="0.5", ls=":", lw=0.9)
    ax.set(xlim=xlim, ylim=ylim)


def _profile_error(profiles):
    if profiles is None or "up_over_ustar_err" not in profiles:
        return math.nan
    return float(np.nanmedian(profiles["up_over_ustar_err"]))


def checks(inputs) -> list:
    wp = inputs.work_precision
    if wp is None:
        return []
    out = []
    for quantity, rows in groups(list(wp.itertuples()), lambda r: r.quantity).items():
        errors, verdicts, tol, ref = {}, [], None, None
        for code, g in groups(rows, lambda r: r.code).items():
            good = [r for r in g if r.status == "ok"]
            if not good:
                errors[code] = "not run" if g[0].status.startswith("missing") else "failed"
                if not g[0].status.startswith("missing"):
                    verdicts.append(False)
                continue
            finest = min(good, key=lambda r: r.dt)
            tol = finest.tolerance
            errors[code] = f"{num(finest.error, 2)} (dt {num(finest.dt, 2)})"
            verdicts.append(finest.error <= finest.tolerance)
        reference = getattr(rows[0], "reference", "") or "the closed form"
        out.append(Check(quantity, reference if isinstance(reference, str) else
                         "the closed form", num(tol), errors,
                         all(verdicts) if verdicts else None, ANCHOR))
    return out
