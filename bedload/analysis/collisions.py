"""Interparticle collisions against y/d (the paper's Fig. 11): the collision frequency
of a grain and the mean free path between its collisions.

A collision is the start of a contact, with another grain or a fixed one; each start
counts for every loose grain of the pair. The starts come from the best a result holds
(`method`):

- "kernel": the native model's `collisions` column (scene key output.collisions): every
  contact begun since the previous frame, counted at every time step — exact;
- "contacts": the contacts table of the saved frames (output.contacts) — a pair present
  at one frame and absent at the one before has begun a contact in between — and, where
  that finds none for a grain, one start for a grain that had no contact at the frame
  before and touched another since (`touched`, kept at every step). A lower bound: two
  contacts begun in one frame interval count once, and a pair that parts and touches
  again between two frames not at all;
- "touched": without a contacts table, the second rule alone (a lower bound as well).

In a packed bed at rest, contacts that carry almost no load open and close as impacts
higher up make the bed vibrate; each closing is a start, so the deposition layer has a
collision frequency too.

Per bin (a step from one frame to the next counts at its midpoint): frequency = starts
per second a grain spends in the bin (1/s); free path = distance travelled in the bin
per start (d).
"""

from __future__ import annotations

import numpy as np

from ..results import Result
from .sampling import Sample
from .stats import ratio

METHODS = {
    "kernel": "contact starts counted by the native model at every time step",
    "contacts": "contacts present at a saved frame and absent at the one before, or one "
                "start where a grain without contact at a frame touched another before "
                "the next; a lower bound (contacts that begin and end between two frames "
                "count once per frame interval at most)",
    "touched": "one start where a grain without contact at a frame touched another before "
               "the next (no contacts table: output.contacts = false); a lower bound",
}


def starts(result: Result, sample: Sample):
    """(method, starts): contacts begun by each loose grain in each step k-1 -> k, as a
    (grain, frame) array (frame 0 of the window: 0)."""
    if sample.COLLISIONS is not None:
        out = sample.COLLISIONS.astype(float).copy()
        out[:, 0] = 0.0
        return "kernel", out
    bound = np.zeros(sample.Y.shape)
    bound[:, 1:] = sample.TOUCHED[:, 1:] & (sample.NCONTACT[:, :-1] == 0)
    contacts = result.contacts
    if not len(contacts):
        return "touched", bound
    return "contacts", np.maximum(bound, _starts_from_contacts(contacts, sample))


def _starts_from_contacts(contacts, sample: Sample) -> np.ndarray:
    t = contacts["t"].to_numpy()
    frame = np.searchsorted(sample.t, t - 1e-9)
    frame = np.minimum(frame, sample.n_frames - 1)
    keep = np.abs(sample.t[frame] - t) < 1e-9
    i, j = contacts["i"].to_numpy()[keep], contacts["j"].to_numpy()[keep]
    frame = frame[keep]
    a, b = np.minimum(i, j), np.maximum(i, j)
    key = a.astype(np.int64) * (int(b.max(initial=0)) + 1) + b
    order = np.lexsort((frame, key))
    key, frame, a, b = key[order], frame[order], a[order], b[order]
    went_on = np.ones(key.size, dtype=bool)  # not present at the frame before
    went_on[1:] = ~((key[1:] == key[:-1]) & (frame[1:] == frame[:-1] + 1))
    went_on &= frame > 0
    out = np.zeros((sample.n_grains, sample.n_frames))
    for grain in (a, b):
        row = np.searchsorted(sample.ids, grain)
        loose = (row < sample.n_grains) & (sample.ids[np.minimum(row, sample.n_grains - 1)]
                                           == grain)
        sel = went_on & loose
        np.add.at(out, (row[sel], frame[sel]), 1.0)
    return out


def collision_sums(sample: Sample, started, batches) -> dict:
    return dict(steps=sample.step_sums(batches=batches),
                path=sample.step_sums(sample.step_length, batches=batches),
                starts=sample.step_sums(started, batches=batches))


def collision_columns(s: dict, sample: Sample) -> dict:
    return dict(collision_frequency=ratio(s["starts"], s["steps"] * sample.frame_s),
                free_path_over_d=ratio(s["path"], s["starts"]))
