"""--mpi N: LIGGGHTS under `mpirun -np N` (domain decomposition along x) and YADE with N
OpenMP threads. A wide bed run with two ranks reads back whole: every frame holds every
grain once, and the packing is the one-rank packing."""

from __future__ import annotations

import numpy as np
import pytest

import bedload
from support.engines import need
from support.scenes import small_bed

pytestmark = pytest.mark.engine

# a wide bed, damped hard so that it has settled into lasting contacts by t = 0
WIDE = {"bed.columns": 40, "bed.layers": 2, "time.packing": 0.03, "time.duration": 0.004,
        "turbulence.enabled": False, "contact.eta_n": 20.0}


def whole(result):
    n = result.meta["n_particles"]
    frames = result.frames
    assert (frames.groupby("t")["id"].apply(lambda ids: sorted(ids) == list(range(n)))).all()
    return frames


def test_liggghts_two_ranks_read_back_whole(tmp_path):
    need("liggghts", mpirun=True)
    scene = small_bed(**WIDE)
    one = bedload.run(scene, engine="liggghts", out=tmp_path / "np1")
    two = bedload.run(scene, engine="liggghts", out=tmp_path / "np2", mpi=2)
    assert two.meta["parallel"] == 2 and "-np" in two.meta["command"]
    assert "2 by 1 by 1 MPI processor grid" in (two.dir / two.meta["log"]).read_text()
    f1, f2 = whole(one), whole(two)
    assert np.array_equal(f1["t"].unique(), f2["t"].unique())
    packed1, packed2 = one.frame(0.0), two.frame(0.0)
    # the ranks sum a grain's forces in another order: rounding, not physics
    assert np.abs(packed1["y"].to_numpy() - packed2["y"].to_numpy()).max() < 1e-7
    assert len(two.contacts) > 0
    pairs = two.contacts.groupby("t").apply(lambda c: len(set(zip(c["i"], c["j"]))) == len(c))
    assert pairs.all()  # a contact cut by the domain boundary is listed once


def test_yade_threads(tmp_path):
    need("yade")
    result = bedload.run(small_bed(**{"time.packing": 0.004, "time.duration": 0.002}),
                         engine="yade", out=tmp_path / "threads", threads=2)
    assert result.meta["parallel"] == 2
    assert "(2 threads)" in result.meta["engine_version"]
    whole(result)
