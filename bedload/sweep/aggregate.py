"""A sweep's tables and figures aggregated over its seeds from its runs' analyses (the
layout: docs/analysis.md, "The sweep")."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..results import atomic_write

ONE_SEED = "one seed: no error (the seed spread is unknown)"


def _mean_with_error(values, errors):
    """Mean over seeds, its error and the seeds' sd (bedload.analysis.stats.seed_mean:
    the larger of the runs' errors propagated and the seeds' spread over sqrt(n))."""
    from ..analysis.stats import seed_mean
    return seed_mean(values, errors)


def aggregate(out, records: list[dict]):
    """Write the sweep's tables and figures from its runs' analyses (docs/analysis.md)."""
    from ..analysis import claims, figures, formulas
    out = Path(out)
    runs = pd.DataFrame(records)
    _csv(out / "runs.csv", runs)
    if runs.empty or "q_star" not in runs:
        return
    done = runs[runs["status"] == "finished"].copy()
    done["analysis"] = [out / r / "analysis" for r in done["run_dir"]]
    groups = list(done.groupby(["engine", "case"], sort=False))
    transport_rows, layer_rows, measured = [], [], []
    profiles_of = {}
    for (engine, case), g in groups:
        tau = float(g["shields"].iloc[0])
        row = dict(engine=engine, case=case, shields=tau, seeds=len(g))
        for key in ("q_star", "q_star_crossings"):
            row[key], row[f"{key}_err"], row[f"{key}_seed_sd"] = _mean_with_error(
                g[key], g[f"{key}_err"])
            row[f"{key}_block_err"] = float(np.sqrt((g[f"{key}_err"] ** 2).sum()) / len(g))
        row.update(_stationarity(g))
        row.update({f"formula_{k}": v for k, v in formulas.evaluate(tau).iloc[0].items()})
        row["formula_median"] = formulas.median(tau)
        transport_rows.append(row)
        profiles_of[(engine, case)] = _seed_mean([pd.read_csv(a / "profiles.csv")
                                                  for a in g["analysis"]], ["y_over_d"])
        _csv(out / "profiles" / engine / f"{case}.csv", profiles_of[(engine, case)])
        layers = _seed_mean([pd.read_csv(a / "modes.csv") for a in g["analysis"]],
                            ["mode", "definition"],
                            value_columns={"thickness_over_d": "thickness_over_d_err"})
        layer_rows.append(layers.assign(engine=engine, case=case, shields=tau))
        tables = [pd.read_csv(a / "measurements.csv", keep_default_na=False,
                              na_values=["", "nan", "NaN"]) for a in g["analysis"]]
        m = _seed_mean(tables, ["quantity", "unit"], value_columns={"value": "err"})
        measured.append(m.assign(engine=engine, case=case, shields=tau,
                                 note=_notes(m["quantity"], tables, len(g))))
    transport = pd.DataFrame(transport_rows)
    _csv(out / "transport.csv", transport)
    layers = pd.concat(layer_rows, ignore_index=True)
    _csv(out / "layers.csv", layers)
    measurements = pd.concat(measured, ignore_index=True)
    _csv(out / "measurements.csv", measurements)
    judged = [claims.evaluate(m.assign(case=m["shields"])).assign(engine=engine)
              for engine, m in measurements.groupby("engine", sort=False)]
    _csv(out / "sweep_claims.csv", pd.concat(judged, ignore_index=True))
    _figures(out / "figures", transport, layers, profiles_of, figures)


def _stationarity(g: pd.DataFrame) -> dict:
    """The runs' stationarity tests (transport.json's `stationary`): how many passed, and
    the seeds whose window failed."""
    if "stationary" not in g:
        return dict(stationary_seeds=math.nan, non_stationary_seeds="")
    steady = g["stationary"].astype(str).str.lower() == "true"
    return dict(stationary_seeds=int(steady.sum()),
                non_stationary_seeds=" ".join(str(k) for k in g.loc[~steady, "seed"]),
                window_rule=str(g["window_rule"].iloc[0]) if "window_rule" in g else "")


def _notes(quantities, tables, seeds: int) -> list[str]:
    """What keeps each seed-mean quantity from deciding a claim: the runs' own notes
    (e.g. no contact starts between frames) and, with one seed, ONE_SEED."""
    own = {}
    for t in tables:
        if "note" in t:
            for q, note in zip(t["quantity"], t["note"].astype(object).fillna("").astype(str)):
                if note:
                    own.setdefault(q, set()).add(note)
    return ["; ".join(sorted(own.get(q, ())) + [ONE_SEED] * (seeds < 2)) for q in quantities]


def _seed_mean(tables: list[pd.DataFrame], keys, value_columns=None) -> pd.DataFrame:
    """Tables of the seeds of one case merged on `keys`: each value column (default:
    every Q with a Q_err) the mean over the seeds that have it with the error of
    `_mean_with_error`, other numeric columns their mean; `seeds` counts the tables."""
    first = tables[0]
    if value_columns is None:
        value_columns = {c: f"{c}_err" for c in first.columns if f"{c}_err" in first.columns}
    plain = [c for c in first.columns if c not in keys and c not in value_columns
             and c not in value_columns.values() and first[c].dtype.kind in "fi"]
    stacked = pd.concat([t.assign(_seed=k) for k, t in enumerate(tables)], ignore_index=True)
    if "y_over_d" in keys:
        stacked["y_over_d"] = stacked["y_over_d"].round(6)
    rows = []
    for key, g in stacked.groupby(keys, sort=True):
        row = dict(zip(keys, key if isinstance(key, tuple) else (key,)))
        for value, err in value_columns.items():
            row[value], row[err], _ = _mean_with_error(g[value], g[err])
        for c in plain:
            row[c] = float(g[c].mean())
        row["seeds"] = int(g["_seed"].nunique())
        rows.append(row)
    return pd.DataFrame(rows)


def _csv(path: Path, table: pd.DataFrame):
    path.parent.mkdir(parents=True, exist_ok=True)
    text = table.to_csv(index=False, float_format="%.10g").encode()
    atomic_write(path, lambda fh: fh.write(text))


def _figures(out: Path, transport, layers, profiles_of, figures):
    points = {engine: (g["shields"].to_numpy(), g["q_star"].to_numpy(),
                       g["q_star_err"].to_numpy())
              for engine, g in transport.groupby("engine", sort=False)}
    figures.transport_figure(points, out / "fig8_transport")
    for engine, g in layers.groupby("engine", sort=False):
        figures.layers_figure({tau: t for tau, t in g.groupby("shields")},
                              out / f"fig7_layers_{engine}")
        by_case = {f"tau* {t['shields'].iloc[0]:g}": profiles_of[(engine, case)]
                   for case, t in transport[transport["engine"] == engine].groupby(
                       "case", sort=False)}
        for name in ("fig5_number_density", "fig6_velocity", "fig9_drag_mean"):
            columns, xlabel, title = figures.PROFILES[name]
            figures.profile_figure(by_case, columns[:1], xlabel, f"{title} ({engine})",
                                   out / f"{name}_{engine}")
