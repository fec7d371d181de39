"""Reading and tampering with a run's results in the tests."""

from __future__ import annotations

import shutil

import numpy as np


def frames_of(result, pid):
    f = result.frames
    return f[f["id"] == pid].reset_index(drop=True)


def doubled_velocities(run, out):
    """A copy at `out` of the run directory `run` whose frames carry twice the grains'
    streamwise velocities (positions untouched): a wrong result for a comparison to see."""
    shutil.copytree(run, out)
    for chunk in sorted((out / "frames").glob("*.npz")):
        with np.load(chunk) as z:
            data = {k: z[k] for k in z.files}
        data["vx"] = 2.0 * data["vx"]
        np.savez(chunk, **data)
    return out
