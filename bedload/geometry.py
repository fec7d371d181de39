"""Close pairs of disks in a strip periodic in x, in numpy alone: validating a scene
needs no compiled kernel.

Centres are binned into cells at least `cutoff` wide. Centres that keep `cutoff` apart
fit at most CROWD to such a cell, so a fuller cell proves a close pair by itself; the
others are rows of slots, and one vectorised comparison per neighbouring cell offset
finds every close pair: O(N).
"""

from __future__ import annotations

import numpy as np

CROWD = 8  # more centres than this in one cell (at most 2 cutoff x 1 cutoff) must be close


def close_pairs(x, y, width: float, cutoff: float, every: bool = False) -> np.ndarray:
    """Pairs (i < j) closer than `cutoff` (minimum image in x), sorted, as an (n, 2)
    array. Where a cell is crowded, the close pairs of its first CROWD + 1 centres,
    unless `every` asks for all of them (points that may crowd, such as neighbours
    within a cutoff wider than d)."""
    x = np.mod(np.asarray(x, dtype=float), width)
    y = np.asarray(y, dtype=float)
    if x.size < 2:
        return np.zeros((0, 2), np.int64)
    ncx = max(1, int(width // cutoff))
    cx = np.minimum((x * (ncx / width)).astype(np.int64), ncx - 1)
    cell = np.floor((y - y.min()) / cutoff).astype(np.int64) * ncx + cx
    order = np.argsort(cell, kind="stable")
    cells, start, count = np.unique(cell[order], return_index=True, return_counts=True)
    if count.max() > CROWD and not every:
        k = int(np.argmax(count > CROWD))
        members = np.sort(order[start[k]:start[k] + CROWD + 1])
        a, b = np.triu_indices(members.size, 1)
        return _close(members[a], members[b], x, y, width, cutoff)
    slots = np.full((cells.size, count.max()), -1, np.int64)
    slots[np.repeat(np.arange(cells.size), count), np.arange(x.size) - np.repeat(start, count)] \
        = order
    ccx, ccy = cells % ncx, cells // ncx
    found = []
    for ox in sorted({-1 % ncx, 0, 1 % ncx}):
        for oy in (-1, 0, 1):
            other = (ccy + oy) * ncx + (ccx + ox) % ncx
            at = np.searchsorted(cells, other).clip(max=cells.size - 1)
            hit = cells[at] == other
            a, b = np.broadcast_arrays(slots[hit][:, :, None], slots[at[hit]][:, None, :])
            keep = (a >= 0) & (a < b)  # b >= 0 follows
            found.append(_close(a[keep], b[keep], x, y, width, cutoff))
    return np.unique(np.concatenate(found), axis=0).reshape(-1, 2)


def _close(i, j, x, y, width, cutoff):
    dx = x[j] - x[i]
    dx -= width * np.round(dx / width)
    close = dx * dx + (y[j] - y[i]) ** 2 < cutoff * cutoff
    return np.column_stack([i[close], j[close]])
