"""Verlet pair list built from a cell grid: O(N) per build.

A pair (i < j) is listed when the centres are closer than the cut-off d + skin
(minimum image across the periodic x seam). The kernel rebuilds the list once some
grain has moved more than skin/2 since the last build, so no contact is missed in
between. Spring histories travel from the old list to the new one by pair key.
Pairs of two fixed grains are never listed: their contact carries no motion.
"""

import numpy as np
from numba import njit


def empty_pairs():
    """The (pi, pj, en, es, act, fn, fs) of a list with no pairs: the first build's `old`."""
    i, f = np.zeros(0, np.int64), np.zeros(0)
    return (i, i, f, f, np.zeros(0, np.uint8), f, f)


@njit(cache=True)
def _x_offsets(ncx):
    # With fewer than three cell columns the -1, 0, +1 stencil would visit a column twice.
    if ncx == 1:
        return np.array([0])
    if ncx == 2:
        return np.array([0, 1])
    return np.array([-1, 0, 1])


@njit(cache=True)
def build_pairs(x, y, invm, width, cutoff, old, np_old):
    """New pair list; old = (pi, pj, en, es, act, fn, fs) of the previous list."""
    n = x.size
    ncx = max(1, int(width / cutoff))
    cw = width / ncx
    ymin, ymax = y.min(), y.max()
    ncy = int((ymax - ymin) / cutoff) + 1
    ncell = ncx * ncy
    head = np.full(ncell, -1, np.int64)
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
    offsets = _x_offsets(ncx)
    cap = 8 * n + 16
    pi = np.empty(cap, np.int64)
    pj = np.empty(cap, np.int64)
    npairs = 0
    half, cut2 = 0.5 * width, cutoff * cutoff
    for i in range(n):
        for ox in offsets:
            a = (cx[i] + ox) % ncx
            for oy in range(-1, 2):
                b = cy[i] + oy
                if b < 0 or b >= ncy:
                    continue
                j = head[b * ncx + a]
                while j >= 0:
                    if j > i and not (invm[i] == 0.0 and invm[j] == 0.0):
                        dx = x[j] - x[i]
                        if dx > half:
                            dx -= width
                        elif dx < -half:
                            dx += width
                        dy = y[j] - y[i]
                        if dx * dx + dy * dy < cut2:
                            if npairs == cap:
                                cap *= 2
                                pi = _grow(pi, cap)
                                pj = _grow(pj, cap)
                            pi[npairs] = i
                            pj[npairs] = j
                            npairs += 1
                    j = nxt[j]
    new = (pi, pj, np.zeros(cap), np.zeros(cap), np.zeros(cap, np.uint8), np.zeros(cap),
           np.zeros(cap))
    _carry_history(n, old, np_old, new, npairs)
    return new + (npairs,)


@njit(cache=True)
def _grow(a, cap):
    out = np.empty(cap, a.dtype)
    out[:a.size] = a
    return out


@njit(cache=True)
def _carry_history(n, old, np_old, new, npairs):
    pi_old, pj_old, en_old, es_old, act_old, fn_old, fs_old = old
    pi, pj, en, es, act, fn, fs = new
    live = 0
    for p in range(np_old):
        if act_old[p]:
            live += 1
    if live == 0:
        return
    keys = np.empty(live, np.int64)
    src = np.empty(live, np.int64)
    k = 0
    for p in range(np_old):
        if act_old[p]:
            keys[k] = pi_old[p] * n + pj_old[p]
            src[k] = p
            k += 1
    order = np.argsort(keys)
    keys = keys[order]
    src = src[order]
    for q in range(npairs):
        key = pi[q] * n + pj[q]
        s = np.searchsorted(keys, key)
        if s < live and keys[s] == key:
            p = src[s]
            en[q] = en_old[p]
            es[q] = es_old[p]
            fn[q] = fn_old[p]
            fs[q] = fs_old[p]
            act[q] = 1


@njit(cache=True)
def pair_topology(pi, pj, npairs, n):
    """Where each grain's pairs are: as i, pairs istart[g]..istart[g+1] (the list is
    built in order of i); as j, pairs jorder[jstart[g]..jstart[g+1]] (a counting sort)."""
    istart = np.zeros(n + 1, np.int64)
    jstart = np.zeros(n + 1, np.int64)
    for p in range(npairs):
        istart[pi[p] + 1] += 1
        jstart[pj[p] + 1] += 1
    for g in range(n):
        istart[g + 1] += istart[g]
        jstart[g + 1] += jstart[g]
    fill = jstart[:n].copy()
    jorder = np.empty(npairs, np.int64)
    for p in range(npairs):
        jorder[fill[pj[p]]] = p
        fill[pj[p]] += 1
    return istart, jstart, jorder
