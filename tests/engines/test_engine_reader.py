"""The engines' dumps read back: LIGGGHTS' image flags wrap around at +-512 (10 bits a
dimension of LAMMPS' 32-bit image count), which a fast grain of a sheared bed reaches
within seconds; the unwrapped x must go on through the wrap, or the seam crossings count
a thousand widths backwards."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from bedload.analysis.transport import crossing_series
from bedload.engines.dumps import IMAGE_PERIOD, Reader

WIDTH = 0.5


def _snapshot(x, ix):
    n = len(x)
    return dict(id=np.arange(1, n + 1, dtype=float), x=np.asarray(x, float),
                ix=np.asarray(ix, float), y=np.zeros(n), vx=np.ones(n), vy=np.zeros(n),
                omegaz=np.zeros(n), ncontact=np.zeros(n), touched=np.zeros(n))


def test_unwrapped_x_goes_on_through_the_image_wrap():
    plan = SimpleNamespace(bodies=[dict(fixed=False), dict(fixed=False)], width=WIDTH,
                           blocks=SimpleNamespace(fluid=False))
    reader = Reader(plan, inertia=1.0)
    # grain 0 runs forward through ix = 511 -> -512 and on, grain 1 backward through
    # -512 -> 511; each frame moves them 0.4 of a width
    positions = np.arange(1275, 1290) * 0.4 * WIDTH  # from 510 widths on
    unwrapped = []
    for k, u in enumerate(positions):
        raw = np.array([u, -u])
        image = np.floor(raw / WIDTH)
        dumped = (image + IMAGE_PERIOD // 2) % IMAGE_PERIOD - IMAGE_PERIOD // 2
        frame = reader.frames(_snapshot(raw - image * WIDTH, dumped), t=0.001 * k)
        unwrapped.append(frame["x_unwrapped"])
    unwrapped = np.array(unwrapped)
    assert np.allclose(unwrapped[:, 0], positions, rtol=0, atol=1e-9)
    assert np.allclose(unwrapped[:, 1], -positions, rtol=0, atol=1e-9)
    # the seam crossings of the two: at most one a grain and step, as many as their true
    # paths cross, never a jump of a thousand
    sample = SimpleNamespace(X=unwrapped.T / WIDTH, width_d=1.0, n_frames=len(positions))
    crossings = crossing_series(sample)
    truth = np.floor(np.array([positions, -positions]) / WIDTH)
    assert np.abs(crossings).max() <= 1
    assert crossings.sum() == (truth[:, -1] - truth[:, 0]).sum()
