"""The pair list and each grain's rows of it, against brute force.

* build_pairs lists exactly the pairs closer than the cut-off (minimum image across
  the periodic seam, no pair of two fixed grains), in order of i, in arrays of exactly
  that length, carrying the history of pairs that stay listed.
* grain_pairs gives every grain its pairs in increasing pair index with its role,
  padded to one width with a pair whose force is zero: the order the serial scatter
  adds contact forces in, which makes the threaded build bit-identical to it.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bedload.native.neighbours import ROLE, build_pairs, empty_pairs, grain_pairs

WIDTH, CUT = 1.0, 0.13


def brute_pairs(x, y, fixed):
    out = set()
    for i in range(x.size):
        for j in range(i + 1, x.size):
            dx = x[j] - x[i]
            dx -= WIDTH * round(dx / WIDTH)
            if dx * dx + (y[j] - y[i]) ** 2 < CUT * CUT and not (fixed[i] and fixed[j]):
                out.add((i, j))
    return out


grains = st.integers(2, 60).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.0, WIDTH, exclude_max=True), min_size=n, max_size=n),
    st.lists(st.floats(0.0, 0.5), min_size=n, max_size=n),
    st.lists(st.booleans(), min_size=n, max_size=n)))


@settings(max_examples=60, deadline=None)
@given(grains)
def test_pair_list_is_the_brute_force_one(g):
    x, y, fixed = (np.array(a) for a in g)
    invm = np.where(fixed, 0.0, 1.0)
    pairs = build_pairs(x, y, invm, WIDTH, CUT, empty_pairs())
    assert pairs.i.size == len(brute_pairs(x, y, fixed))
    assert set(zip(pairs.i.tolist(), pairs.j.tolist())) == brute_pairs(x, y, fixed)
    assert np.all(np.diff(pairs.i) >= 0)

    # history travels with the pair key to the next list
    pairs.e_n[:] = np.arange(pairs.i.size) + 1.0
    pairs.active[:] = 1
    again = build_pairs(x, y, invm, WIDTH, CUT, pairs)
    assert np.array_equal(again.e_n, pairs.e_n) and np.array_equal(again.active, pairs.active)


@settings(max_examples=60, deadline=None)
@given(grains)
def test_grain_rows_list_each_grains_pairs_in_pair_order(g):
    x, y, fixed = (np.array(a) for a in g)
    pairs = build_pairs(x, y, np.where(fixed, 0.0, 1.0), WIDTH, CUT, empty_pairs())
    pi, pj, npairs = pairs.i, pairs.j, pairs.i.size
    rows = grain_pairs(pi, pj, npairs, x.size, npairs)
    for grain in range(x.size):
        row = rows[grain].astype(np.int64)
        pair, as_j = row & ~int(ROLE), (row & int(ROLE)) != 0
        mine = [p for p in range(npairs) if grain in (pi[p], pj[p])]
        assert pair[:len(mine)].tolist() == mine  # increasing pair index
        assert np.all(pair[len(mine):] == npairs) and not as_j[len(mine):].any()  # padding
        for p, j_role in zip(pair[:len(mine)], as_j):
            assert j_role == (pj[p] == grain)
