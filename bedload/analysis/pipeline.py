"""One analysis of one result: prepare, accumulate, conclude — and the files of
`bedload analyze`.

`Analysis(result)` prepares the window's frames (bedload.analysis.sampling), classifies
the trajectories (modes), counts collisions, chooses the batches from the autocorrelation
of the profile series (stats) and sums every per-frame quantity per batch and bin; every
table is then a function of those sums, with its jackknife error. Nothing loops over
frames.

Files (`write`): profiles.csv, modes.csv (the layers of Fig. 7), segments.csv (the
classified trajectories), collisions.csv, transport.json, measurements.csv, claims.csv,
the packed bed (bed.json, bed.csv, bed_grains.csv: bedload.analysis.bed), analysis.json
(window, batches, parameters) and figures/ (PNG and SVG); docs/analysis.md describes
every column.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..constants import HEX_LAYER, KS_OVER_Z0
from ..results import Result, atomic_write, atomic_write_json
from . import bed as bed_module
from . import claims, collisions, modes, profiles, quantities
from .quantities import LAYER_WINDOW
from .sampling import BIN_WIDTH, Grid, Sample
from .stats import choose_batches, jackknife_table
from .transport import transport
from .window import window as make_window


class Analysis:
    """Everything the paper's figures show for one result. Tables (DataFrames in y/d):
    `profiles`, `layers` (Fig. 7; modes.csv), `collisions`, `segments` (the classified
    trajectories), `measurements` (the claims' quantities) and `claims`; `transport` is
    a dict; `bed` the packed bed at t = 0 (bedload.analysis.bed; None without a frame
    there)."""

    def __init__(self, result: Result, t_from: float | None = None, t_to: float | None = None,
                 bin_width: float = BIN_WIDTH, rules: modes.ModeRules = modes.ModeRules()):
        self.result = result
        self.rules = rules
        self.window = make_window(result, t_from, t_to)
        sample = self.sample = Sample(result, self.window, bin_width)
        scene = sample.scene
        self.y_zero = scene.fluid.ks_over_d / KS_OVER_Z0  # d: where the log law is zero
        self.fluid_U = profiles.fluid_velocity(sample)
        self.transport = transport(sample)
        self.trajectories = modes.classify(sample, rules)
        self.collision_method, started = collisions.starts(result, sample)
        self.batches = choose_batches(sample.n_frames, sample.frame_s,
                                      *profiles.batch_series(sample))
        # a window one layer spacing tall must fit wholly below and above every grain
        self.layer_grid = Grid.covering(sample.grid.lo - HEX_LAYER,
                                        sample.grid.edges[-1] + HEX_LAYER,
                                        HEX_LAYER / LAYER_WINDOW)
        self.sums = dict(profiles.profile_sums(sample, self.batches),
                         **modes.mode_sums(sample, self.trajectories, self.batches),
                         **collisions.collision_sums(sample, started, self.batches),
                         **quantities.snapshot_sums(sample, self.batches),
                         **quantities.exchange_sums(sample, self.trajectories, self.batches),
                         area_layer=sample.area_sums(self.layer_grid, self.batches))
        self.profiles = self._profiles()
        self.layers = self._layers()
        self.collisions = self._collisions()
        self.measurements = quantities.measure(self)
        self.claims = claims.evaluate(self.measurements)
        self.bed = bed_module.measure_result(result)

    @property
    def segments(self) -> pd.DataFrame:
        return self.trajectories.segments

    def bin_columns(self, totals: dict) -> dict:
        s = self.sample
        return dict(profiles.profile_columns(totals, s),
                    **collisions.collision_columns(totals, s),
                    **modes.probability_columns(totals, s))

    def columns(self, totals: dict) -> dict:
        """Every profile and layer quantity from totals of the batch sums, with the
        totals themselves (what the claims' quantities are functions of)."""
        s = self.sample
        return dict(totals, **self.bin_columns(totals),
                    **modes.layer_columns(totals, s, self.rules), **modes.share_columns(totals, s))

    def _profiles(self) -> pd.DataFrame:
        table = jackknife_table(self.bin_columns, self.sums, inflation=self.batches.inflation)
        s = self.sample
        out = dict(y_over_d=s.grid.centres,
                   grains=self.sums["count"].sum(0) / self.sums["frames"].sum())
        for name, (value, err) in table.items():
            out[name] = value
            out[name + "_err"] = err
            if name == "up_over_ustar":
                out["U_over_ustar"] = self.fluid_U
        return pd.DataFrame(out)

    def _layers(self) -> pd.DataFrame:
        table = jackknife_table(lambda t: modes.layer_columns(t, self.sample, self.rules),
                                self.sums, inflation=self.batches.inflation)
        quantised = self.sample.grid.step / np.sqrt(6.0)  # two edges, each step / sqrt(12)
        rows = []
        for mode in modes.MODES:
            for layer in modes.LAYERS:
                key = f"{mode}_{layer}"
                value, err = table[key + "_thickness"]
                rows.append(dict(mode=mode, definition=layer, thickness_over_d=float(value),
                                 thickness_over_d_err=float(np.hypot(err, quantised)),
                                 bottom_over_d=float(table[key + "_bottom"][0]),
                                 top_over_d=float(table[key + "_top"][0])))
        return pd.DataFrame(rows)

    def _collisions(self) -> pd.DataFrame:
        p = self.profiles
        return pd.DataFrame(dict(
            y_over_d=p["y_over_d"], collision_frequency=p["collision_frequency"],
            collision_frequency_err=p["collision_frequency_err"],
            free_path_over_d=p["free_path_over_d"],
            free_path_over_d_err=p["free_path_over_d_err"], starts=self.sums["starts"].sum(0),
            method=self.collision_method))

    def record(self) -> dict:
        """analysis.json: what was averaged and how."""
        meta = self.result.meta
        return dict(run=str(self.result.dir), engine=meta.get("engine"),
                    engine_version=meta.get("engine_version"),
                    scene_hash=meta.get("scene_hash"), run_steps=meta.get("steps"),
                    run_wall_time_s=meta.get("wall_time_s"),
                    shields=self.sample.scene.fluid.shields,
                    **self.window.record(), n_frames=self.sample.n_frames,
                    frame_s=self.sample.frame_s, n_grains=self.sample.n_grains,
                    bin_width_d=self.sample.grid.step, blocks=self.batches.record(),
                    transport_blocks={k: self.transport[k] for k in
                                      ("block_s", "n_blocks", "tau_int_s", "block_limited",
                                       "block_inflation", "stationary", "drift_z")},
                    collisions=dict(method=self.collision_method,
                                    meaning=collisions.METHODS[self.collision_method]),
                    mode_rules=self.rules.record())


def analyze(result: Result, t_from: float | None = None, **options) -> Analysis:
    """The analysis of `result` over the window from t_from (default: after the spin-up,
    bedload.analysis.window) to its last frame."""
    return Analysis(result, t_from=t_from, **options)


def _csv(path: Path, table: pd.DataFrame):
    text = table.to_csv(index=False, float_format="%.10g").encode()
    atomic_write(path, lambda fh: fh.write(text))


def write(analysis: Analysis, out, figures: bool = True, extra: dict | None = None) -> list[Path]:
    """Write the analysis' files into directory `out`; analysis.json (with `extra` added)
    last, so its presence says the rest is whole. Returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    tables = dict(profiles=analysis.profiles, modes=analysis.layers,
                  segments=analysis.segments, collisions=analysis.collisions,
                  measurements=analysis.measurements, claims=analysis.claims)
    for name, table in tables.items():
        _csv(out / f"{name}.csv", table)
        paths.append(out / f"{name}.csv")
    # `run` names the run directory to whoever finds these files elsewhere (the report)
    atomic_write_json(out / "transport.json",
                      dict(analysis.transport, run=str(analysis.result.dir.resolve())))
    paths.append(out / "transport.json")
    if analysis.bed is not None:
        for name, table in (("bed", analysis.bed.profile), ("bed_grains", analysis.bed.grains)):
            _csv(out / f"{name}.csv", table)
            paths.append(out / f"{name}.csv")
        atomic_write_json(out / "bed.json", analysis.bed.record)
        paths.append(out / "bed.json")
    if figures:
        from . import figures as figure_module
        paths += figure_module.analysis_figures(analysis, out / "figures")
    atomic_write_json(out / "analysis.json", dict(analysis.record(), **(extra or {})))
    paths.append(out / "analysis.json")
    return paths


def analyze_dir(run_dir, out=None, t_from: float | None = None, figures: bool = True) -> int:
    """`bedload analyze`: analyse a run directory, write the files, print a summary."""
    from ..results import open_result
    result = open_result(run_dir)
    analysis = analyze(result, t_from=t_from)
    out = Path(out) if out else result.dir / "analysis"
    write(analysis, out, figures=figures)
    t = analysis.transport
    verdicts = analysis.claims["verdict"].value_counts()
    steady = ("steady" if t["stationary"] else
              f"NOT STATIONARY: halves differ by {t['drift_z']:.2g} errors")
    print(f"t = {t['t_from']:g} .. {t['t_to']:g} s (batches of {t['block_s']:.3g} s): "
          f"q* = {t['q_star']:.4g} +- {t['q_star_err']:.2g} (flux), "
          f"{t['q_star_crossings']:.4g} +- {t['q_star_crossings_err']:.2g} (seam crossings); "
          f"{steady}")
    if analysis.bed is not None:
        b = {k: "-" if v is None else v for k, v in analysis.bed.record.items()}
        print(f"packed bed ({b['preparation']}): mean |psi_6| = {b['psi6_mean']:.4}, "
              f"{b['coordination']:.3} contacts a grain, solid fraction "
              f"{b['solid_fraction_bulk']:.4}, roughness {b['roughness_d']:.3} d")
    print("claims: " + (", ".join(f"{n} {v}" for v, n in verdicts.items()) or "none for "
                        f"tau* = {analysis.sample.scene.fluid.shields:g}") + f" -> {out}")
    return 0

