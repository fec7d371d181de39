"""Stability: `bedload check`'s table (bedload.stability.stability) for every
scene; the map of each code against the check's prediction (columns: mode, damping
ratio, inertia; rows: dt / dt_crit) and the paper's extreme cases in every code (the
cells of crosscheck suite 5, in its summary.json); the observed stability boundary of
each column and code against the predicted one (the suite's stiffness/boundary.csv);
the extreme cases on the paper's bed run forced by the campaign (extremes.csv). Runs are
classified and held against the check in the cross-check's words
(bedload.crosscheck.stiffness: stable, inaccurate, blew-up, timed-out, failed; agree,
conservative, unsafe, undecided)."""

from __future__ import annotations

import math

import pandas as pd

from ...stability import stability
from ..cases import groups, label
from ..figures import at_least_a_decade, embed, ordered, panels
from ..page import Cell, Check, Missing, Section, Table, num

ANCHOR = "stability"
TITLE = "Stability"
OBSERVED = {"stable": "tab:green", "inaccurate": "tab:orange", "blew-up": "tab:red",
            "timed-out": "0.6", "failed": "k"}
PREDICTED = {"stable": "o", "unstable": "X"}
AGREEMENT_CSS = {"agree": "pass", "conservative": "warn", "unsafe": "fail", "undecided": "",
                 "failed": "fail", "not-run": ""}
OBSERVED_CSS = {"stable": "pass", "inaccurate": "warn", "blew-up": "fail", "timed-out": "",
                "failed": "fail", "not-run": ""}
AGREEMENTS = ("agree", "conservative", "unsafe", "undecided", "failed", "not-run")
BOUNDARY = "stiffness/boundary.csv"  # in a cross-check's directory


def scenes(inputs) -> dict:
    """{label: Scene} of every scene the report knows, once per hash."""
    out = {}
    for run in inputs.runs:
        out.setdefault(run.scene.hash, (label(run.dir), run.scene))
    for name, scene in sorted(inputs.scenes.items()):
        out.setdefault(scene.hash, (name, scene))
    return dict(out.values())


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "The critical time steps of every scene (what `bedload check` prints), "
                      "the stiffness and time-step map of each code against that prediction, "
                      "and what the extreme cases do when run past the limit.")
    alike = {}  # scenes whose tables are the same (seeds, durations) share their rows
    for name, scene in scenes(inputs).items():
        table = stability(scene)
        key = (scene.time.dt, table.to_csv())
        alike.setdefault(key, (table, scene.time.dt, []))[2].append(name)
    rows = []
    for table, dt, names in alike.values():
        for row in table.itertuples():
            rows.append([", ".join(names), f"{row.kind} {getattr(row, 'mode', '')}".strip(),
                         num(row.m_star), num(row.omega), num(row.dt_crit), num(dt),
                         num(row.omega_dt), num(row.zeta), num(row.e, 5), num(row.t_contact),
                         Cell("stable", "pass") if row.stable else Cell("unstable", "fail"),
                         getattr(row, "note", "") or ""])
    if rows:
        section.add(Table(["scene", "mode", "m* (kg)", "omega (1/s)", "dt_crit (s)", "dt (s)",
                           "omega dt", "zeta", "e", "t_contact (s)", "check", "note"], rows,
                          "bedload check: critical time step of each mode"))
    else:
        section.add(Missing("scenes", "bedload run SCENE --out DIR  (or bedload validate)"))
    if inputs.cells is not None:
        grid, paper = split(inputs.cells)
        if len(grid):
            section.add(*_stiffness_map(grid))
        if len(paper):
            section.add(_cells_table(paper, "The paper's cases in every code (crosscheck "
                                            "suite 5), forced past the check where it "
                                            "refuses them"))
    else:
        section.add(Missing("the map of each code (the cells of crosscheck suite 5 in its "
                            "summary.json)", "bedload crosscheck stiffness --out DIR"))
    table = boundaries(inputs)
    if table is not None:
        section.add(_boundary_table(table))
    else:
        section.add(Missing("the observed stability boundary of each mode and code "
                            f"(crosscheck suite 5's {BOUNDARY})",
                            "bedload crosscheck stiffness --out DIR"))
    if inputs.extremes is not None:
        section.add(_cells_table(inputs.extremes, "The extreme cases on the paper's bed, "
                                                  "forced by the campaign"))
    else:
        section.add(Missing("the extreme cases on the paper's bed (extremes.csv: the "
                            "paper's dt = 2e-5 s forced, tau* = 5, kn = 100 x Table 1)",
                            "bedload validate --only stability"))
    return section


def split(cells):
    """(the map's cells, the paper's cases) of suite 5: a paper case has no fraction of
    dt_crit of its own."""
    return cells[cells["fraction"].notna()], cells[cells["fraction"].isna()]


def _cells_table(table, caption: str) -> Table:
    return Table(["case", "code", "kn (N/m)", "dt (s)", "dt_crit (s)", "dt / dt_crit",
                  "check predicts", "what the run did", "against the check", "why"],
                 [[r["case"], r["code"], num(r["kn"]), num(r["dt"]), num(r["dt_crit"]),
                   num(r["dt"] / r["dt_crit"], 3), r["predicted"],
                   Cell(r["observed"], OBSERVED_CSS.get(r["observed"], "")),
                   Cell(r["agreement"], AGREEMENT_CSS.get(r["agreement"], "")),
                   _text(r.get("reason"))] for r in table.to_dict("records")], caption)


def boundaries(inputs) -> pd.DataFrame | None:
    """Every cross-check's boundary table (suite 5), or None where none has one."""
    tables = []
    for c in inputs.crosschecks:
        path = c.dir / BOUNDARY
        if path.is_file():
            try:
                tables.append(pd.read_csv(path).assign(source=str(path)))
            except (OSError, ValueError, pd.errors.ParserError) as exc:
                inputs.problems.append(f"{path}: {exc}")
    return pd.concat(tables, ignore_index=True) if tables else None


def _boundary_table(table) -> Table:
    rows = []
    for r in table.to_dict("records"):
        located = r.get("bisection") == "located"
        rows.append([r["column"], r["code"], r["limiting_mode"], num(r["predicted"]),
                     num(r["observed"]) if located else "",
                     f"{num(r['lo'])} - {num(r['hi'])}" if located else "",
                     num(r["ratio"], 3) if located else "", str(int(r["runs"])),
                     r["bisection"],
                     Cell(r["agreement"], AGREEMENT_CSS.get(r["agreement"], "")),
                     _text(r.get("evidence"))])
    return Table(["column (mode-zeta-inertia)", "code", "check's limiting mode",
                  "predicted dt_crit (s)", "observed dt_crit (s)", "bracket (s)",
                  "observed / predicted", "runs", "bisection", "against the check",
                  "what the first unstable run showed"], rows,
                 "The stability boundary located (crosscheck suite 5): each column's "
                 "critical step in each code by bisection to 2 % from the check's "
                 "prediction; unsafe where it lies below the prediction by more than the "
                 "bracket, conservative where above; a time-out leaves it undecided")


def _text(value) -> str:
    return value if isinstance(value, str) else ""


def _columns_of(table) -> pd.Series:
    """The map's column of each cell: its mode, damping ratio and inertia (a summary of
    the kn x dt map before it had columns: its kn)."""
    if "column" in table and table["column"].notna().all():
        return table["column"].astype(str)
    return table["kn"].map(lambda kn: f"kn {num(kn)}")


def _stiffness_map(table):
    codes = ordered(table["code"])
    names = list(dict.fromkeys(_columns_of(table)))
    where = {n: k for k, n in enumerate(names)}
    fig, axes = panels(len(codes), width=3.6, height=1.5 + 0.35 * len(names), sharey=True)
    rows = []
    for ax, code in zip(axes, codes):
        t = table[table["code"] == code]
        y = _columns_of(t).map(where)
        for observed, colour in OBSERVED.items():
            for predicted, marker in PREDICTED.items():
                pick = (t["observed"] == observed) & (t["predicted"] == predicted)
                ax.scatter(t["dt_over_crit"][pick], y[pick], c=colour, marker=marker,
                           s=40, label=f"{observed}, check: {predicted}")
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        ax.set(xscale="log", xlabel="dt / dt_crit (check)", title=code)
        ax.set_yticks(range(len(names)), names, fontsize=7)
        at_least_a_decade(ax)
        rows.append([code, len(t), *[int((t["agreement"] == a).sum()) for a in AGREEMENTS]])
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    fig.subplots_adjust(bottom=0.3, left=0.25)
    fig.legend(unique.values(), unique.keys(), loc="lower center", ncol=3, fontsize=7)
    return [embed(fig, "The map (crosscheck suite 5): each column a mode, damping ratio and "
                       "inertia at one kn; what each code did (colour) against the check's "
                       "prediction (marker); the dashed line is dt = dt_crit"),
            Table(["code", "cells", *AGREEMENTS], rows,
                  "The map cell by cell against the check: agree; conservative, the check "
                  "refused a step the run survived; unsafe, the check passed a step the "
                  "run did not survive; undecided, an engine's time-out; failed, a run "
                  "that crashed with no sign of a blow-up")]


def _check(name: str, rows) -> Check:
    """One dashboard row: the check's verdict against what the runs did, per code;
    failed where a run was unsafe, not decided where none ran."""
    errors, ran = {}, []
    for code, of_code in groups(rows, lambda r: r["code"]).items():
        done = [r for r in of_code if r["agreement"] != "not-run"]
        ran += done
        errors[code] = ", ".join(f"{sum(r['agreement'] == a for r in of_code)} {a}"
                                 for a in AGREEMENTS if any(r["agreement"] == a
                                                            for r in of_code))
    passed = None if not ran else not any(r["agreement"] == "unsafe" for r in ran)
    return Check(f"check's verdict against the runs: {name}", "what the forced runs do",
                 "no unsafe step", errors, passed, ANCHOR)


def checks(inputs) -> list:
    out = []
    if inputs.cells is not None:
        grid, paper = split(inputs.cells)
        if len(grid):
            out.append(_check("the map", grid.to_dict("records")))
        for case, rows in groups(paper.to_dict("records"), lambda r: r["case"]).items():
            out.append(_check(f"{case} (crosscheck)", rows))
    table = boundaries(inputs)
    if table is not None:
        out.append(_boundary_check(table))
    if inputs.extremes is not None:
        for case, rows in groups(inputs.extremes.to_dict("records"),
                                 lambda r: r["case"]).items():
            out.append(_check(f"{case} (paper bed)", rows))
    return out


def _boundary_check(table) -> Check:
    """The dashboard's row of the boundary: observed / predicted per code (the lowest),
    failed where a boundary is unsafe, not decided where none was located."""
    errors, located = {}, []
    for code, rows in groups(table.to_dict("records"), lambda r: r["code"]).items():
        ratios = [r["ratio"] for r in rows if r.get("bisection") == "located"
                  and not math.isnan(r["ratio"])]
        located += [r for r in rows if r.get("bisection") == "located"]
        errors[code] = (f"{min(ratios):.3g}-{max(ratios):.3g} over {len(ratios)} of "
                        f"{len(rows)}") if ratios else f"none of {len(rows)} located"
    passed = None if not located else not any(r["agreement"] == "unsafe" for r in
                                              table.to_dict("records"))
    return Check("observed / predicted critical step (crosscheck suite 5, bisection)",
                 "the check's dt_crit", ">= 1 / 1.02 (unsafe below)", errors, passed, ANCHOR)
