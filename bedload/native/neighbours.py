"""Verlet pair list built from a cell grid: O(N) per build.

A pair (i < j) is listed when the centres are closer than the cut-off d + skin
(minimum image across the periodic x seam). The kernel rebuilds the list once some
grain has moved more than skin/2 since the last build, so no contact is missed in
between. Spring histories travel from the old list to the new one by pair key.
Pairs of two fixed grains are never listed: their contact carries no motion.
The grains of a pair are 32-bit indices (PAIR_INDEX): the kernel reads them for every
listed pair at every step, half the bytes of 64-bit ones (2^31 grains would take some
700 GB of state, so nothing is lost).
"""

import numpy as np

from .jit import kernel
from .structures import Pairs


PAIR_INDEX = np.int32  # the grains of a pair (i, j)


def empty_pairs() -> Pairs:
    """A list with no pairs: the first build's `old`."""
    i, f = np.zeros(0, PAIR_INDEX), np.zeros(0)
    return Pairs(i, i, f, f, np.zeros(0, np.uint8), f, f, np.zeros(0, np.uint8))


@kernel
def _fill(x, y, inv_mass, width, cutoff, pi, pj):
    """List the pairs into pi, pj; returns their number, or -1 when more than fit.
    Nothing is reassigned inside the loops, so they carry no reference counting."""
    n = x.size
    ncx = max(1, int(width / cutoff))
    cw = width / ncx
    ymin, ymax = y.min(), y.max()
    ncy = int((ymax - ymin) / cutoff) + 1
    head = np.full(ncx * ncy, -1, np.int64)
    nxt = np.empty(n, np.int64)
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    # Insert in reverse so every cell lists its grains in increasing id: a fixed order.
    for i in range(n - 1, -1, -1):
        a = min(int(x[i] / cw), ncx - 1)
        b = min(int((y[i] - ymin) / cutoff), ncy - 1)
        cx[i] = a
        cy[i] = b
        c = b * ncx + a
        nxt[i] = head[c]
        head[c] = i
    # With fewer than three cell columns the -1, 0, +1 stencil would visit one twice.
    ox0 = -1 if ncx >= 3 else 0
    nox = min(ncx, 3)
    cap = pi.size
    npairs = 0
    half, cut2 = 0.5 * width, cutoff * cutoff
    for i in range(n):
        for k in range(nox):
            a = (cx[i] + ox0 + k) % ncx
            for b in range(max(cy[i] - 1, 0), min(cy[i] + 2, ncy)):
                j = head[b * ncx + a]
                while j >= 0:
                    if j > i and not (inv_mass[i] == 0.0 and inv_mass[j] == 0.0):
                        dx = x[j] - x[i]
                        if dx > half:
                            dx -= width
                        elif dx < -half:
                            dx += width
                        dy = y[j] - y[i]
                        if dx * dx + dy * dy < cut2:
                            if npairs == cap:
                                return -1
                            pi[npairs] = i
                            pj[npairs] = j
                            npairs += 1
                    j = nxt[j]
    return npairs


@kernel
def build_pairs(x, y, inv_mass, width, cutoff, old):
    """New pair list (structures.Pairs) carrying the histories of `old`. The arrays hold
    exactly the pairs (a 2-D grain has at most a handful within the cut-off, so the
    first guess of the count, 8 per grain, only grows in an overlapping heap)."""
    cap = 8 * x.size + 16
    while True:
        pi = np.empty(cap, PAIR_INDEX)
        pj = np.empty(cap, PAIR_INDEX)
        npairs = _fill(x, y, inv_mass, width, cutoff, pi, pj)
        if npairs >= 0:
            break
        cap *= 2
    # a pair new to the list was farther than the cut-off at the last build: apart
    new = Pairs(pi[:npairs].copy(), pj[:npairs].copy(), np.zeros(npairs), np.zeros(npairs),
                np.zeros(npairs, np.uint8), np.zeros(npairs), np.zeros(npairs),
                np.ones(npairs, np.uint8))
    _carry_history(x.size, old, new)
    return new


@kernel
def _carry_history(n, old, new):
    """Copy the springs, forces and flags of every pair of `old` that is in contact, or
    has not been apart since, to the same pair (i, j) of `new`."""
    live = 0
    for p in range(old.i.size):
        if old.active[p] or not old.apart[p]:
            live += 1
    if live == 0:
        return
    keys = np.empty(live, np.int64)
    src = np.empty(live, np.int64)
    k = 0
    for p in range(old.i.size):
        if old.active[p] or not old.apart[p]:
            keys[k] = old.i[p] * n + old.j[p]
            src[k] = p
            k += 1
    order = np.argsort(keys)
    keys = keys[order]
    src = src[order]
    for q in range(new.i.size):
        key = new.i[q] * n + new.j[q]
        s = np.searchsorted(keys, key)
        if s < live and keys[s] == key:
            p = src[s]
            new.e_n[q] = old.e_n[p]
            new.e_s[q] = old.e_s[p]
            new.f_n[q] = old.f_n[p]
            new.f_s[q] = old.f_s[p]
            new.active[q] = old.active[p]
            new.apart[q] = old.apart[p]
