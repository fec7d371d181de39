"""Moving modes (the paper's Fig. 4): each stretch of a trajectory classified as
suspension, transition, saltation or sheet flow by the paper's rules i)-v); the
existence probability of each mode against y/d; the thickness of each mode's layer,
"whole" and "pure" (Fig. 7).

A trajectory is cut into hops at its landings: a landing is a saved frame where the
grain's elevation has a local minimum and it touches another grain (a contact in the
step before or after), so a suspended grain that sways up and down without contact makes
one long hop, and a collision in mid-air, which is no minimum, does not cut a hop. The
rules, as implemented, with every threshold a field of `ModeRules`:

i)   a hop longer than `suspension_length` (path length) is suspension;
iii) so suspension ends at the next landing: a deposition on the bed, or the frequent
     up-and-down motion that begins with a landing;
v)   a hop whose vertical range is under `sheet_amplitude` is sheet flow ("frequently
     up-and-down motion, the amplitude of which is within the particle diameter");
ii)  in any other hop, a contact-free step in which the grain accelerates upward (its
     vertical acceleration, from the saved velocities, above `transition_acceleration`
     g: the fluid holds it up against gravity, so the trajectory is upward concave) is
     transition from saltation to suspension — a part of a trajectory, as [A] in Fig. 4;
iv)  the rest of such a hop is saltation (a hop that free flight would trace as a
     downward parabola).

Every step of a grain slower than `rest_speed` rests and belongs to no moving mode.

The existence probability of mode m in a bin is the trajectory length in mode m there
over the trajectory length in all moving modes there, as the paper measures it ("the
length of trajectories in each layer"). A mode's whole layer is where its probability is
at least `existence`; its pure layer where it is at least 1 - `existence` (no other mode
coexists); thicknesses count the bins holding at least `min_share` of all moving length.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ..constants import REST_SPEED
from .sampling import Sample
from .stats import ratio

MODES = ("suspension", "transition", "saltation", "sheetflow")
REST = "rest"
SUSPENSION, TRANSITION, SALTATION, SHEET, RESTING = range(5)
NAMES = (*MODES, REST)
LAYERS = ("whole", "pure")


@dataclass(frozen=True)
class ModeRules:
    suspension_length: float = 200.0  # d: rule i, "longer than a few hundred diameters"
    sheet_amplitude: float = 1.0  # d: rule v, "amplitude within the particle diameter"
    transition_acceleration: float = 0.0  # g: rule ii, upward concave above this
    rest_speed: float = REST_SPEED  # m/s: a slower grain rests (no moving mode)
    existence: float = 0.05  # 1: a mode exists in a bin where its probability is this
    min_share: float = 1e-3  # 1: bins with less of the moving length count in no layer

    def record(self) -> dict:
        return asdict(self)


class Trajectories:
    """The classification of a window: `step_mode` (grain x frame; the mode of the step
    that ends at the frame, -1 at the window's first frame) and `segments`, one row per
    stretch of consecutive hops of a grain in one mode: id, mode (suspension, saltation,
    sheetflow, or rest where the grain never moved), t_start, t_end, hops, steps, length_d
    (path), dx_d, y_start_d, y_min_d, y_max_d, contacts (steps with a contact) and
    transition_steps (the steps of rule ii within it)."""

    def __init__(self, step_mode: np.ndarray, segments: pd.DataFrame):
        self.step_mode = step_mode
        self.segments = segments


def landings(sample: Sample) -> np.ndarray:
    """(grain, frame): the frame is a local minimum of y with a contact beside it."""
    y, touched = sample.Y, sample.TOUCHED
    out = np.zeros(y.shape, dtype=bool)
    out[:, 1:-1] = ((y[:, 1:-1] < y[:, :-2]) & (y[:, 1:-1] <= y[:, 2:])
                    & (touched[:, 1:-1] | touched[:, 2:]))
    return out


def classify(sample: Sample, rules: ModeRules = ModeRules()) -> Trajectories:
    ng, m = sample.n_grains, sample.n_frames - 1
    new = landings(sample)[:, :-1].ravel()  # a hop starts at a landing frame
    new[::m] = True
    first = np.flatnonzero(new)
    steps = np.diff(np.append(first, ng * m))
    grain, j0 = first // m, first % m
    path = np.add.reduceat(sample.step_length[:, 1:].ravel(), first)
    y_min, y_max = _range(sample, grain, j0, steps)
    hop = np.full(first.size, SALTATION, dtype=np.int8)
    hop[y_max - y_min < rules.sheet_amplitude] = SHEET
    hop[path >= rules.suspension_length] = SUSPENSION

    touched = sample.TOUCHED[:, 1:].ravel()
    rising = np.diff(sample.VY, axis=1).ravel() / sample.frame_s
    upward = ~touched & (rising > rules.transition_acceleration * sample.scene.run.gravity)
    speed = np.hypot(sample.VX, sample.VY)[:, 1:].ravel()
    per_step = np.repeat(hop, steps)
    per_step[(per_step == SALTATION) & upward] = TRANSITION
    resting = speed < rules.rest_speed
    per_step[resting] = RESTING
    step_mode = np.full((ng, sample.n_frames), -1, dtype=np.int8)
    step_mode[:, 1:] = per_step.reshape(ng, m)

    still = np.add.reduceat(resting.astype(np.int64), first) == steps
    named = np.where(still, RESTING, hop)
    # one segment per stretch of consecutive hops of one grain in one mode
    cut = np.ones(first.size, dtype=bool)
    cut[1:] = (grain[1:] != grain[:-1]) | (named[1:] != named[:-1])
    seg = np.flatnonzero(cut)
    j_end = (j0 + steps)[np.append(seg[1:], first.size) - 1]
    g = grain[seg]
    segments = pd.DataFrame(dict(
        id=sample.ids[g], mode=np.asarray(NAMES)[named[seg]], t_start=sample.t[j0[seg]],
        t_end=sample.t[j_end], hops=np.diff(np.append(seg, first.size)),
        steps=np.add.reduceat(steps, seg), length_d=np.add.reduceat(path, seg),
        dx_d=sample.X[g, j_end] - sample.X[g, j0[seg]], y_start_d=sample.Y[g, j0[seg]],
        y_min_d=np.minimum.reduceat(y_min, seg), y_max_d=np.maximum.reduceat(y_max, seg),
        contacts=np.add.reduceat(np.add.reduceat(touched.astype(np.int64), first), seg),
        transition_steps=np.add.reduceat(
            np.add.reduceat((per_step == TRANSITION).astype(np.int64), first), seg)))
    return Trajectories(step_mode, segments)


def _range(sample: Sample, grain, j0, steps):
    """Lowest and highest elevation of each hop over its frames j0 .. j0 + steps."""
    n_pts = steps + 1
    offsets = np.cumsum(n_pts) - n_pts
    run = np.repeat(np.arange(steps.size), n_pts)
    frame = np.repeat(j0, n_pts) + (np.arange(n_pts.sum()) - np.repeat(offsets, n_pts))
    y = sample.Y[grain[run], frame]
    return np.minimum.reduceat(y, offsets), np.maximum.reduceat(y, offsets)


def mode_sums(sample: Sample, trajectories: Trajectories, batches) -> dict:
    """Trajectory length (d) in each mode and bin, per batch."""
    return {f"len_{name}": sample.step_sums(sample.step_length * (trajectories.step_mode == k),
                                            batches=batches)
            for k, name in enumerate(NAMES)}


def _moving(s: dict):
    return sum(s[f"len_{name}"] for name in MODES)


def probability_columns(s: dict, sample: Sample) -> dict:
    """Existence probability of each moving mode per bin."""
    moving = _moving(s)
    return {f"p_{name}": ratio(s[f"len_{name}"], moving) for name in MODES}


def layer_columns(s: dict, sample: Sample, rules: ModeRules) -> dict:
    """Thickness (d), bottom and top (y/d of the outer bin edges) of each mode's whole
    and pure layer: scalars named <mode>_<layer>_{thickness,bottom,top}; and the
    thickness of the bins where saltation coexists with suspension and with sheet flow,
    coexist_saltation_{suspension,sheetflow}."""
    moving = _moving(s)
    counted = moving >= rules.min_share * moving.sum() if moving.sum() > 0 else moving > 0
    edges = sample.grid.edges
    out = {}
    for name in MODES:
        p = ratio(s[f"len_{name}"], moving)
        for layer, level in zip(LAYERS, (rules.existence, 1.0 - rules.existence)):
            inside = counted & (p >= level)
            k = np.flatnonzero(inside)
            out[f"{name}_{layer}_thickness"] = inside.sum() * sample.grid.step
            out[f"{name}_{layer}_bottom"] = edges[k[0]] if k.size else np.nan
            out[f"{name}_{layer}_top"] = edges[k[-1] + 1] if k.size else np.nan
    exists = {name: counted & (ratio(s[f"len_{name}"], moving) >= rules.existence)
              for name in ("saltation", "suspension", "sheetflow")}
    for other in ("suspension", "sheetflow"):
        both = exists["saltation"] & exists[other]
        out[f"coexist_saltation_{other}"] = both.sum() * sample.grid.step
    return out


def share_columns(s: dict, sample: Sample) -> dict:
    """Share of each moving mode in the whole moving trajectory length."""
    moving = _moving(s).sum()
    return {f"share_{name}": ratio(s[f"len_{name}"].sum(), moving) for name in MODES}
