"""The pair list and its shares, against brute force.

* build_pairs lists exactly the pairs closer than the cut-off (minimum image across
  the periodic seam, no pair of two fixed grains), in order of i, in arrays of exactly
  that length, carrying the history of pairs that stay listed.
* kernel.work_arrays cuts the grains into consecutive shares, each with the pairs whose
  i it holds, and lists the pairs between two shares in pair order, each under the
  share of its i and of its j: what lets every share add its grains' forces in the
  serial pass's order, which makes the threaded build bit-identical to it.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bedload.native.kernel import work_arrays
from bedload.native.neighbours import build_pairs, empty_pairs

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
@given(grains, st.integers(1, 5))
def test_blocks_hold_consecutive_grains_and_their_pairs(g, shares):
    x, y, fixed = (np.array(a) for a in g)
    pairs = build_pairs(x, y, np.where(fixed, 0.0, 1.0), WIDTH, CUT, empty_pairs())
    pi, pj, n = pairs.i, pairs.j, x.size
    work = work_arrays(pairs, n, shares)
    g_start, p_start = work.grain_start.astype(int), work.pair_start.astype(int)
    assert g_start[0] == 0 and g_start[-1] == n and np.all(np.diff(g_start) >= 0)
    block_of = np.searchsorted(g_start, np.arange(n), side="right") - 1
    for b in range(shares):  # a share's pairs: those whose i it holds, consecutive
        own = np.flatnonzero(block_of[pi] == b)
        assert own.tolist() == list(range(p_start[b], p_start[b + 1]))
    crossing = np.flatnonzero(block_of[pi] != block_of[pj])
    assert work.cross.astype(int).tolist() == crossing.tolist()  # in pair order
    for b in range(shares):
        first = int(work.cross_first[b])
        assert work.cross[first:].astype(int).tolist()[:1] == \
            crossing[crossing >= p_start[b]].tolist()[:1]
        into = work.into[work.into_start[b]:work.into_start[b + 1]].astype(int)
        assert work.cross[into].astype(int).tolist() == \
            crossing[block_of[pj[crossing]] == b].tolist()
    if shares == 1:
        assert work.cross.size == 0
