"""Constructed results with known answers for the analysis tests: grain tracks given as
(grain, frame) arrays are written through bedload.results.ResultWriter, so the analysis
reads them exactly as it reads a run of any engine; and, for the report's tests, a run
directory with the analysis outputs given and no frames.

Elevations are flow coordinates (m, y = 0 at the flow origin: meta y_origin = 0).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import bedload
from bedload import Scene
from bedload.results import ResultWriter

D = 0.005  # m
FRAME = 1e-3  # s between frames
COLUMNS = 5  # grains per layer: the domain is COLUMNS * D wide


def scene(**dotted) -> Scene:
    """The paper's bed scene (u*, gravity, the domain width) at tau* = 1, any keys
    overridden."""
    return Scene().replace(**{"fluid.shields": 1.0, "bed.columns": COLUMNS, **dotted})


def times(duration: float, frame: float = FRAME) -> np.ndarray:
    return np.arange(round(duration / frame) + 1) * frame


def tracks(n_grains: int, n_frames: int, **columns) -> dict:
    """Frame columns as (grain, frame) arrays: zeros, never touched, unless given."""
    shape = (n_grains, n_frames)
    out = dict(x_unwrapped=np.zeros(shape), y=np.zeros(shape), vx=np.zeros(shape),
               vy=np.zeros(shape), omega=np.zeros(shape), touched=np.zeros(shape, bool),
               ncontact=np.zeros(shape, np.int64))
    out.update({k: np.broadcast_to(np.asarray(v), shape).copy() for k, v in columns.items()})
    return out


def write_result(out, scene_: Scene, t: np.ndarray, track: dict, contacts: dict | None = None,
                 fixed_y: float | None = None):
    """A finished run directory holding the given tracks (plus, with fixed_y, a fixed row
    at that elevation, m) and contacts (columns t, i, j, ... as arrays); returns the
    Result."""
    n, nf = track["y"].shape
    width = scene_.width
    n_fixed = 0 if fixed_y is None else COLUMNS
    w = ResultWriter(out, scene_, dict(engine="synthetic", y_origin=0.0, dt=FRAME))
    for k in range(nf):
        xu = np.concatenate([(np.arange(n_fixed) + 0.5) * D, track["x_unwrapped"][:, k]])
        cols = dict(t=np.full(n + n_fixed, t[k]), id=np.arange(n + n_fixed),
                    x=np.mod(xu, width), x_unwrapped=xu)
        for name in ("y", "vx", "vy", "omega", "touched", "ncontact", "fdx", "fdy",
                     "collisions"):
            if name not in track:
                continue
            fixed_value = fixed_y if name == "y" else 0
            cols[name] = np.concatenate([np.full(n_fixed, fixed_value,
                                                 dtype=track[name].dtype), track[name][:, k]])
        cols["fixed"] = np.arange(n + n_fixed) < n_fixed
        w.add("frames", cols)
    if contacts is not None:
        w.add("contacts", contacts)
    w.close("finished", steps=nf, wall_time_s=0.0)
    return bedload.open_result(out)



def analysed_run(out, scene_: Scene, q_star: float = 1.0, q_star_err: float = 0.1,
                 files: dict | None = None) -> Path:
    """A run directory of `scene_` (one grain moving 1 d in three frames) and its analysis in
    out/analysis: transport.json with q* from the flux and the crossings alike, and
    `files` ({name: a dict, written as JSON, or a DataFrame, as CSV}); the report's
    inputs of an analysed run, its analysis given, not computed."""
    t = times(2 * FRAME)
    write_result(out, scene_, t, tracks(1, t.size, x_unwrapped=np.linspace(0.0, D, t.size)))
    analysis = Path(out) / "analysis"
    analysis.mkdir()
    (analysis / "transport.json").write_text(json.dumps(dict(
        q_star=q_star, q_star_err=q_star_err, q_star_crossings=q_star,
        q_star_crossings_err=q_star_err, t_from=1.0, t_to=4.0, block_s=0.5)))
    for name, content in (files or {}).items():
        if isinstance(content, dict):
            (analysis / name).write_text(json.dumps(content))
        else:
            content.to_csv(analysis / name, index=False)
    return Path(out)
