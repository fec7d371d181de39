"""The keys a flume run needs (bed.grains, fluid.depth_from, fluid.channel_width): each
checked in one line where it would mean nothing, and a deposition rains bed.grains."""

from __future__ import annotations

import pytest

from bedload import Scene
from bedload.errors import SceneError
from bedload.placement import initial_bodies

RAINED = {"bed.preparation": "deposition", "time.packing": 2.0}


def test_a_deposition_rains_its_grains():
    s = Scene().replace(**RAINED, **{"bed.columns": 10, "bed.layers": 3, "bed.grains": 25})
    bodies = initial_bodies(s)
    assert s.n_loose == 25 and int((~bodies.fixed).sum()) == 25
    assert Scene().replace(**RAINED).n_loose == 5 * 14 - 1  # 0: columns x layers - 1


@pytest.mark.parametrize("dotted, words", [
    ({"bed.grains": 20}, "has no effect with bed.preparation = \"lattice\""),
    ({**RAINED, "bed.columns": 5, "bed.layers": 2, "bed.grains": 11},
     "11 grains need bed.layers >= 3"),
    ({"fluid.channel_width": 0.0065}, "has no effect with fluid.coupling = \"one-way\""),
    ({"fluid.cell_size": 0.05}, "has no effect with fluid.coupling = \"one-way\""),
    ({"fluid.coupling": "two-way", "fluid.channel_width": 0.004}, "narrower than a grain"),
])
def test_a_key_that_would_mean_nothing_is_refused_in_one_line(dotted, words):
    with pytest.raises(SceneError) as err:
        Scene().replace(**dotted)
    assert words in str(err.value) and "\n" not in str(err.value)
