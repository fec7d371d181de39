"""Error against run time. For each quantity with a known answer the error
against the closed form as dt changes, against the marginal time of the run (its wall
time less that of the same scene cut short, so that an engine's start-up cancels; the
whole wall time where a table has no marginal time), every code on one log-log plot with
its observed order (work_precision.csv); for the statistical
quantities (q*, profiles) the standard error against simulated duration and wall time
(transport.json and profiles.csv of analysed runs)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import sensitivity
from ..cases import case_of, groups, shown, variant_of
from ..figures import at_least_a_decade, embed, ordered, panels, style
from ..page import Cell, Check, Missing, Section, Table, num

ANCHOR = "work-precision"
TITLE = "Error against run time"
GUIDES = (1, 2)  # orders of the guide lines: error ~ (wall time)^-p when wall ~ 1/dt


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "Known answers: the relative error against the closed form at each dt, "
                      "down to the production steps (1e-6 s native, 2e-6 s engines), against "
                      "the marginal time of the run (its wall time less that of the same "
                      "scene cut to an eighth of its steps: an engine's start-up cancels), "
                      "with the order observed from the slope of log(error) against "
                      "log(dt). Statistical answers: the standard "
                      "error of q* and of the profiles against the simulated duration and "
                      "the wall time.")
    wp = inputs.work_precision
    if wp is None:
        section.add(Missing("the work-precision table (work_precision.csv)",
                            "bedload validate --only work-precision"))
    else:
        section.add(*_known_answers(wp))
    bands = sensitivity.bands(inputs.runs)
    section.add(*_statistical(inputs, bands))
    section.add(*_dt_study(inputs, bands))
    return section


def dt_study(inputs):
    """q* against dt: the sweeps that set time.dt (sweep.json `settings`), their seeds'
    mean q* and its error (transport.csv), for each code and case run at two dt or more;
    rows (code, case, shields, dt, seeds, q*, error)."""
    import pandas as pd
    rows = []
    for where, config in inputs.sweeps:
        dt = (config.get("settings") or {}).get("time.dt")
        path = Path(where) / "transport.csv"
        if dt is None or not path.is_file():
            continue
        try:
            table = pd.read_csv(path)
        except (OSError, ValueError):
            continue
        for r in table.itertuples():
            rows.append(dict(code=r.engine, case=r.case, shields=r.shields, dt=float(dt),
                             seeds=int(r.seeds),
                             q_star=r.q_star, q_star_err=r.q_star_err, sweep=str(where)))
    if not rows:
        return None
    study = pd.DataFrame(rows)
    many = study.groupby(["code", "case"])["dt"].transform("nunique") > 1
    study = study[many].sort_values(["code", "case", "dt"])
    return study if len(study) else None


def _dt_study(inputs, bands) -> list:
    """q* against dt, beside the model-form band of its case (`bands`)."""
    study = dt_study(inputs)
    if study is None:
        return [Missing("q* against dt at tau* = 1.5 (sweeps of paper_tau1.50 that set "
                        "time.dt to 0.5, 1 and 2 x 1e-6 s, several seeds)",
                        "bedload validate --only sweep")]
    fig, (ax,) = panels(1, width=5.4, height=3.8)
    rows = []
    for (code, case), g in study.groupby(["code", "case"]):
        ax.errorbar(g["dt"], g["q_star"], yerr=g["q_star_err"], capsize=3, ms=6,
                    **style(code), ls="-")
        ax.lines[-1].set_label(f"{case}, {code}")
        for r in g.itertuples():
            rows.append([case, code, num(r.dt), str(r.seeds), num(r.q_star),
                         num(r.q_star_err, 3), sensitivity.band_text(bands, code, r.shields)])
    ax.set(xscale="log", xlabel="dt (s)", ylabel="q* (seeds' mean)",
           title="q* against the time step")
    ax.legend(fontsize=7)
    return [embed(fig, "q* against dt, the seeds' mean with its error (the larger of the "
                       "block error and the seeds' spread over sqrt(n)): a step short "
                       "enough leaves q* within its error"),
            Table(["case", "code", "dt (s)", "seeds", "q*", "error of q*", "model-form band"],
                  rows, "The dt study of q* (sweeps that set time.dt), beside the range of q* "
                        "over the paper's case and its variants")]


def observed_order(dts, errors) -> float:
    """Least-squares slope of log(error) against log(dt) over the finite, positive
    errors; nan with fewer than two."""
    dts, errors = np.asarray(dts, dtype=float), np.asarray(errors, dtype=float)
    keep = np.isfinite(errors) & (errors > 0)
    if np.unique(dts[keep]).size < 2:
        return math.nan
    return float(np.polyfit(np.log(dts[keep]), np.log(errors[keep]), 1)[0])


def _ok(wp):
    return wp[(wp["status"] == "ok") & np.isfinite(wp["error"]) & (wp["error"] > 0)]


def _cost(table):
    """(column, label) of the run's cost: the marginal time where the table has it for
    every point, else the whole wall time."""
    if "marginal_s" in table and len(table) and (table["marginal_s"] > 0).all():
        return "marginal_s", "marginal time of the run (s): wall less a short run's"
    return "wall_s", "wall time of the run (s), start-up included"


def _known_answers(wp) -> list:
    blocks, rows = [], []
    ok = _ok(wp)
    quantities = list(dict.fromkeys(wp["quantity"]))
    for quantity in quantities:
        q = ok[ok["quantity"] == quantity]
        if q.empty:
            continue
        cost, xlabel = _cost(q)
        fig, (ax,) = panels(1, width=5.4, height=3.8)
        for code in ordered(q["code"]):
            g = q[q["code"] == code].sort_values("dt")
            order = observed_order(g["dt"], g["error"])
            ax.loglog(g[cost], g["error"], label=f"{code} (order {order:.2f})", ms=6,
                      **style(code))
        _guides(ax, q, cost)
        at_least_a_decade(ax)
        ax.set(xlabel=xlabel, ylabel="relative error", title=quantity)
        ax.legend(fontsize=7)
        setup = _first(q, "setup")
        what = "marginal time" if cost == "marginal_s" else "wall time"
        blocks.append(embed(fig, f"{quantity}{f' ({setup})' if setup else ''}: error against "
                                 f"{_first(q, 'reference') or 'the closed form'} as dt changes, "
                                 f"against the run's {what}; dotted: error ~ ({what})^-1 "
                                 f"and ^-2"))
    for (quantity, code), g in groups(list(wp.itertuples()),
                                      lambda r: (r.quantity, r.code)).items():
        good = [r for r in g if r.status == "ok"]
        if not good:
            rows.append([quantity, code, "", "", "", "", "", "", "",
                         Cell(g[0].status, "warn")])
            continue
        finest = min(good, key=lambda r: r.dt)
        order = observed_order([r.dt for r in good], [r.error for r in good])
        rows.append([quantity, code, f"{num(min(r.dt for r in good))} .. "
                     f"{num(max(r.dt for r in good))}", num(finest.error, 3), num(order, 3),
                     num(finest.tolerance), num(finest.wall_s, 3),
                     _blank(getattr(finest, "marginal_s", None)),
                     _blank(getattr(finest, "ns_per_particle_step", None)),
                     Cell("ok" if len(good) == len(g) else
                          "; ".join(sorted({r.status for r in g if r.status != 'ok'})),
                          "pass" if len(good) == len(g) else "warn")])
    blocks.append(Table(["quantity", "code", "dt (s)", "error at the finest dt",
                         "observed order", "tolerance", "wall (s) at the finest dt",
                         "marginal (s) at the finest dt", "marginal ns / particle-step",
                         "runs"],
                        rows, "Known answers: the finest dt of each code, and the order "
                              "over all of its dt; the marginal time is the run's wall "
                              "time less that of the same scene cut to an eighth of its "
                              "steps (blank where the difference is lost in the start-up's "
                              "jitter)"))
    return blocks


def _blank(x) -> str:
    """A number, blank where there is none (not measured, or lost in the jitter)."""
    return "" if x is None or not math.isfinite(float(x)) else num(x, 3)


def _first(table, column: str) -> str:
    """The first entry of an optional column of work_precision.csv, or ''."""
    if column not in table or table[column].isna().all():
        return ""
    return str(table[column].dropna().iloc[0])


def _guides(ax, q, cost: str = "wall_s"):
    """Dotted lines of slope -1 and -2 through the middle of the points, across the
    plot (whose limits they leave as they are)."""
    x0 = float(np.exp(np.log(q[cost]).mean()))
    y0 = float(np.exp(np.log(q["error"]).mean()))
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    span = np.geomspace(*xlim, 20)
    for p in GUIDES:
        ax.loglog(span, y0 * (span / x0) ** -p, color="0.5", ls=":", lw=0.9)
        x_label = min(xlim[1], x0 * (ylim[0] / y0) ** (-1.0 / p))
        ax.annotate(f"slope -{p}", (x_label, y0 * (x_label / x0) ** -p), fontsize=7,
                    color="0.4", ha="right", va="bottom")
    ax.set(xlim=xlim, ylim=ylim)


def _statistical(inputs, bands) -> list:
    """The standard errors of each analysed run and window; beside the q* of a paper
    case, its model-form band (`bands`)."""
    analysed = [r for r in inputs.runs if r.analysis and r.analysis.transport]
    if not analysed:
        return [Missing("the standard error of q* and of the profiles against duration "
                        "(transport.json and profiles.csv of analysed runs, and of their "
                        "shorter windows)", "bedload validate --only sweep  (or bedload "
                        "analyze RUN_DIR --from T --out RUN_DIR/window-Ts)")]
    fig, axes = panels(3, width=3.6, height=3.3)
    rows, slopes = [], []
    cases = list(dict.fromkeys(case_of(r.scene) for r in analysed))
    for run in analysed:
        points = sorted((a.span, _wall(run, a), a.transport["q_star_err"],
                         _profile_error(a.profiles), a) for a in run.analyses if a.transport)
        case = case_of(run.scene)
        for ax, (x, y) in zip(axes, ((0, 2), (1, 2), (0, 3))):
            shown_points = [(p[x], p[y]) for p in points if p[x] > 0 and p[y] > 0]
            if shown_points:  # a log axis shows no zero (a bin every batch saw alike)
                ax.loglog(*zip(*shown_points), ms=5, lw=0.7, marker=style(run.code)["marker"],
                          color=f"C{cases.index(case) % 10}", label=f"{case}, {run.code}")
        for span, wall, err, profile_err, a in points:
            t = a.transport
            rows.append([shown(a.dir, inputs.roots), case, run.code,
                         f"{num(t['t_from'])} .. {num(t['t_to'])}", num(span), num(wall, 3),
                         num(t["q_star"]), num(err, 3), _band(bands, run),
                         num(t["block_s"], 3), num(profile_err, 3)])
        if len(points) > 1:
            spans = [p[0] for p in points]
            slopes.append([shown(run.dir, inputs.roots), case, run.code, len(points),
                           num(observed_order(spans, [p[2] for p in points]), 3),
                           num(observed_order(spans, [p[3] for p in points]), 3)])
    for ax, (xlabel, ylabel) in zip(axes, (
            ("simulated duration averaged (s)", "standard error of q*"),
            ("wall time of a run that long (s)", "standard error of q*"),
            ("simulated duration averaged (s)", "median standard error of u_p/u*"))):
        ax.set(xlabel=xlabel, ylabel=ylabel)
        if not ax.get_lines():
            ax.text(0.5, 0.5, "no positive error", ha="center", transform=ax.transAxes)
            continue
        _half_guide(ax)
        at_least_a_decade(ax)
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    axes[0].legend(unique.values(), unique.keys(), fontsize=6)
    fig.subplots_adjust(wspace=0.45)
    blocks = [embed(fig, "Standard errors (block averages) against the averaged duration and "
                         "the wall time: each run's analysis and its shorter windows (the "
                         "last T s of the run), joined; colour the case, marker the code; "
                         "dotted: error ~ T^-1/2"),
              Table(["analysis", "case", "code", "window (s)", "averaged (s)", "wall (s)",
                     "q*", "error of q*", "model-form band", "block (s)",
                     "median error of u_p/u*"], rows,
                    "Statistical errors of the analysed runs and windows; the wall time of a "
                    "window is that of a run which reaches the window's length after the "
                    "same spin-up, at the run's own cost per simulated second")]
    if slopes:
        blocks.append(Table(["run", "case", "code", "windows", "slope: error of q*",
                             "slope: error of u_p/u*"], slopes,
                            "Slope of log(standard error) against log(averaged duration), "
                            "least squares over each run's windows (-1/2 where the blocks "
                            "are independent and the flow steady)"))
    return blocks


def _band(bands, run) -> str:
    """The model-form band of a paper case's run; '-' for a variant's or explicit
    bodies'."""
    if run.scene.explicit or variant_of(run.scene):
        return "-"
    return sensitivity.band_text(bands, run.code, run.scene.fluid.shields)


def _wall(run, analysis) -> float:
    """The wall time of a run long enough for this window after the spin-up of the run's
    own analysis, at the run's cost per simulated second (its packing included)."""
    wall = run.meta.get("wall_time_s")
    if not wall:
        return math.nan
    packing = 0.0 if run.scene.explicit else run.scene.time.packing
    spin = run.analysis.transport["t_from"]
    return wall * (packing + spin + analysis.span) / (packing + run.scene.time.duration)


def _half_guide(ax):
    """A dotted line of slope -1/2 through the middle of the points, across the plot."""
    lines = ax.get_lines()
    if not lines:
        return
    x = np.concatenate([line.get_xdata() for line in lines]).astype(float)
    y = np.concatenate([line.get_ydata() for line in lines]).astype(float)
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if not keep.any():
        return
    x0, y0 = float(np.exp(np.log(x[keep]).mean())), float(np.exp(np.log(y[keep]).mean()))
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
