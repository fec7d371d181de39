"""Section 3, stability: `bedload check`'s table (bedload.stability.stability) for every
scene; the kn x dt map of each code against check's prediction (crosscheck suite 5,
stiffness_map.csv); the extreme cases run forced (the campaign's extremes.csv)."""

from __future__ import annotations

from ...stability import stability
from ..cases import groups
from ..figures import embed, ordered, panels
from ..page import Cell, Check, Missing, Section, Table, num

ANCHOR = "stability"
OUTCOMES = {"stable": "tab:green", "inaccurate": "tab:orange", "blew up": "tab:red"}


def scenes(inputs) -> dict:
    """{label: Scene} of every scene the report knows, once per hash."""
    out = {}
    for run in inputs.runs:
        out.setdefault(run.scene.hash, (run.dir.name, run.scene))
    for name, scene in sorted(inputs.scenes.items()):
        out.setdefault(scene.hash, (name, scene))
    return dict(out.values())


def build(inputs) -> Section:
    section = Section(ANCHOR, "Stability",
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
    if inputs.stiffness is not None:
        section.add(*_stiffness_map(inputs.stiffness))
    else:
        section.add(Missing("the kn x dt map of each code (stiffness_map.csv of crosscheck "
                            "suite 5)", "bedload crosscheck stiffness --out DIR"))
    if inputs.extremes is not None:
        section.add(Table(["case", "code", "dt (s)", "dt_crit (s)", "check predicts",
                           "what the run did", "detail"],
                          [[r.case, r.code, num(r.dt), num(r.dt_crit), r.predicted,
                            Cell(r.outcome, _css(r.outcome)), r.detail]
                           for r in inputs.extremes.itertuples()],
                          "The extreme cases, forced past the check where it refuses them"))
    else:
        section.add(Missing("the extreme cases (extremes.csv: the paper's dt = 2e-5 s "
                            "forced, tau* = 5, kn = 100 x Table 1)",
                            "bedload validate --only stability"))
    return section


def _css(outcome: str) -> str:
    return {"stable": "pass", "inaccurate": "warn", "missing": ""}.get(outcome, "fail")


def _stiffness_map(table):
    codes = ordered(table["code"])
    fig, axes = panels(len(codes), width=3.6, height=3.4, sharey=True)
    rows = []
    for ax, code in zip(axes, codes):
        t = table[table["code"] == code]
        ratio = t["dt"] / t["dt_crit"]
        for outcome, colour in OUTCOMES.items():
            sel = t["outcome"] == outcome
            for predicted, marker in (("stable", "o"), ("unstable", "X")):
                pick = sel & (t["predicted"] == predicted)
                ax.scatter(ratio[pick], t["kn"][pick], c=colour, marker=marker, s=40,
                           label=f"{outcome}, check: {predicted}")
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        ax.set(xscale="log", yscale="log", xlabel="dt / dt_crit (check)", title=code)
        cells = [agreement(p, o) for p, o in zip(t["predicted"], t["outcome"])]
        rows.append([code, len(t), sum(c is True for c in cells), sum(c is False for c in cells),
                     sum(c is None for c in cells)])
    axes[0].set_ylabel("kn (N/m)")
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    fig.legend(unique.values(), unique.keys(), loc="lower center", ncol=3, fontsize=7,
               bbox_to_anchor=(0.5, -0.12))
    return [embed(fig, "kn x dt: what each code did (colour) against check's prediction "
                       "(marker); the dashed line is dt = dt_crit"),
            Table(["code", "cells", "check agrees", "check disagrees", "not decided"], rows,
                  "The map cell by cell against the check (bedload.report.sections.stability."
                  "agreement)")]


def agreement(predicted: str, outcome: str):
    """Whether a run bears out the check: a step the check calls stable must not blow up
    and one it calls unstable must blow up or leave the bed moving. A stable step whose
    bed does not come to rest (light damping, too short a packing) is not decided."""
    if predicted == "unstable":
        return outcome in ("blew up", "inaccurate")
    return {"stable": True, "blew up": False}.get(outcome)


def _decided(verdicts):
    if any(v is False for v in verdicts):
        return False
    return None if not verdicts or any(v is None for v in verdicts) else True


WORDS = {True: "agrees", False: "disagrees", None: "not decided"}


def checks(inputs) -> list:
    out = []
    if inputs.extremes is not None:
        for case, rows in groups(list(inputs.extremes.itertuples()), lambda r: r.case).items():
            ran = [r for r in rows if r.outcome not in ("missing", "failed")]
            verdicts = [agreement(r.predicted, r.outcome) for r in ran]
            out.append(Check(f"check's verdict against the run: {case}",
                             "what the forced run does", "agree",
                             {r.code: f"{WORDS[v]} ({r.outcome})" for r, v in zip(ran, verdicts)},
                             _decided(verdicts), ANCHOR))
    if inputs.stiffness is not None:
        errors, verdicts = {}, []
        for code, g in inputs.stiffness.groupby("code"):
            cells = [agreement(p, o) for p, o in zip(g["predicted"], g["outcome"])]
            verdicts += cells
            errors[code] = (f"{sum(c is True for c in cells)} of {len(cells)} cells agree, "
                            f"{sum(c is False for c in cells)} disagree")
        out.append(Check("check's verdict across the kn x dt map", "each code's runs",
                         "every cell", errors, _decided(verdicts), ANCHOR))
    return out
