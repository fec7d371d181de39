"""A stored run guards the hand-tuned kernel: a short paper-scene run (packing, then
sheared flow with turbulence, contacts and contact starts on) must give the stored
frames, contacts and energy bit for bit.

A change meant to alter results stores a new reference, on purpose and in its own
commit, with

    BEDLOAD_STORE_REGRESSION=1 .venv/bin/pytest tests/io/test_regression.py

(the test then skips, saying so). The flow table is computed in long double
(bedload.flow), so the run is the same on every x86-64 processor.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from support.scenes import shipped

STORED = Path(__file__).resolve().parents[1] / "data" / "regression_paper_tau1.50.npz"
STREAMS = ("frames", "contacts", "energy")


def short_paper_run(run_scene):
    scene = shipped("paper_tau1.50").replace(**{
        "time.packing": 0.05, "time.duration": 0.05, "output.every": 5e-3,
        "output.contacts": True, "output.collisions": True})
    return run_scene(scene)


def test_short_paper_run_is_the_stored_one(run_scene):
    result = short_paper_run(run_scene)
    now = {f"{stream}/{column}": getattr(result, stream)[column].to_numpy()
           for stream in STREAMS for column in getattr(result, stream).columns}
    if os.environ.get("BEDLOAD_STORE_REGRESSION") == "1":
        np.savez_compressed(STORED, **now)
        pytest.skip(f"stored a new reference run in {STORED}")
    with np.load(STORED) as z:
        stored = {k: z[k] for k in z.files}
    assert sorted(now) == sorted(stored), "the columns changed"
    differ = [k for k in stored if not (now[k].shape == stored[k].shape and
                                        np.array_equal(now[k], stored[k], equal_nan=True))]
    moved = result.frames["x_unwrapped"].max() - result.frames["x_unwrapped"].min()
    assert moved > 0 and result.frames["collisions"].sum() > 0  # the run does something
    assert not differ, (f"{len(differ)} columns differ from the stored run ({differ[:5]}); "
                        f"if the change is meant to alter results, store a new one "
                        f"(see this module's docstring)")
