"""Initial particle placement, shared by every engine so that all start from the same bodies.

Bed scenes: a fixed row of `columns` grains resting on y = 0 (centres at d/2, or raised
at random by multiples of d/12 where bed.fixed_heights = "random"), then
columns x layers - 1 loose grains placed as `bed.preparation` says (docs/model.md, "Bed
and packing"). "lattice": `layers` loose rows, staggered by d/2, the top one holding
columns - 1 grains. Rows are spaced d (1 + 2 jitter) + a small gap apart so that the
random displacement of up to `jitter` d never creates an overlap (an incremental
spring would forgive it). Grains of a full row touch their neighbours, so they are
displaced vertically only; a row with room to spare is displaced in x as well.
Ids are the array index: the fixed row first, then the loose rows bottom-up.
"deposition": the loose grains at random non-overlapping positions above the fixed row,
to be rained onto it by the packing stage; ids in the order they were drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .constants import DEPOSITION_COLUMN, FIXED_HEIGHT_STEPS, ROW_GAP
from .scene import Body, Scene


@dataclass
class Bodies:
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    fixed: np.ndarray  # bool

    def __len__(self):
        return len(self.x)


def initial_bodies(scene: Scene) -> Bodies:
    if scene.explicit:
        b = scene.body
        return Bodies(*(np.array([getattr(o, k) for o in b], dtype=float)
                        for k in ("x", "y", "vx", "vy", "omega")),
                      fixed=np.array([o.fixed for o in b], dtype=bool))
    return _bed(scene)


def _bed(scene: Scene) -> Bodies:
    d, bed, width = scene.particles.diameter, scene.bed, scene.width
    rng = np.random.default_rng(scene.run.seed)
    xs, ys, fixed = [], [], []
    if bed.fixed_row:
        xs += list((np.arange(bed.columns) + 0.5) * width / bed.columns)
        ys += list(0.5 * d + _lifts(scene, rng))
        fixed += [True] * bed.columns
    if bed.preparation == "deposition":
        x, y = _rained(scene, rng)
        return _bodies(np.concatenate([xs, x]), np.concatenate([ys, y]),
                       np.concatenate([fixed, np.zeros(x.size, bool)]))
    dy = d * (1.0 + 2.0 * bed.jitter + ROW_GAP)
    y_first = 0.5 * d + (dy + scene.fixed_lift if bed.fixed_row else 0.0)
    for layer in range(bed.layers):
        n = bed.columns - 1 if layer == bed.layers - 1 else bed.columns
        spacing = width / n
        stagger = 0.5 * d if layer % 2 == 0 else 0.0
        x = (np.arange(n) + 0.5) * spacing + stagger
        room = max(0.0, 0.5 * (spacing - d) * 0.99)
        x += rng.uniform(-1.0, 1.0, n) * min(bed.jitter * d, room)
        y = y_first + layer * dy + rng.uniform(-1.0, 1.0, n) * bed.jitter * d
        xs += list(np.mod(x, width))
        ys += list(y)
        fixed += [False] * n
    return _bodies(np.array(xs), np.array(ys), np.array(fixed, dtype=bool))


def _lifts(scene: Scene, rng) -> np.ndarray:
    """How far each fixed grain's centre lies above d/2: nothing for a level row; for
    bed.fixed_heights = "random", k d / FIXED_HEIGHT_STEPS with k uniform in
    0 .. FIXED_HEIGHT_STEPS - 1 (grains side by side at spacing d never overlap)."""
    n, d = scene.bed.columns, scene.particles.diameter
    if scene.bed.fixed_heights == "level":
        return np.zeros(n)
    return rng.integers(0, FIXED_HEIGHT_STEPS, n) * d / FIXED_HEIGHT_STEPS


def _bodies(x, y, fixed) -> Bodies:
    """Grains at rest at (x, y)."""
    zeros = np.zeros(len(x))
    return Bodies(np.asarray(x, float), np.asarray(y, float), zeros.copy(), zeros.copy(),
                  zeros.copy(), np.asarray(fixed, dtype=bool))


DRAWS = 256  # candidate positions drawn from the generator at a time
TRIES = 10_000  # draws per grain at most: the column is sparse enough to need a few


def deposition_column(scene: Scene) -> tuple[float, float]:
    """(lowest, highest) centre elevation a rained grain may start at: clear of the
    fixed row at its highest (a deposition has one: scene.py), DEPOSITION_COLUMN x layers
    d up."""
    d = scene.particles.diameter
    low = 0.5 * d + scene.fixed_lift + d * (1.0 + ROW_GAP)
    return low, low + DEPOSITION_COLUMN * scene.bed.layers * d


def _rained(scene: Scene, rng) -> tuple[np.ndarray, np.ndarray]:
    """The loose grains of a deposition: random sequential placement, x uniform over the
    periodic width and y uniform over `deposition_column`; a draw that comes closer than
    d to a grain already placed (minimum image in x) is drawn again. Grains are binned
    in cells at least d wide, so a draw is compared with the 3 x 3 cells around it."""
    d, width, n = scene.particles.diameter, scene.width, scene.n_loose
    low, high = deposition_column(scene)
    ncx = int(width // d)
    cell_w = width / ncx
    cells: dict = {}
    x, y = np.empty(n), np.empty(n)
    placed = tries = 0
    while placed < n:
        for u, v in rng.random((DRAWS, 2)):
            xc, yc = u * width, low + v * (high - low)
            cx, cy = min(int(xc / cell_w), ncx - 1), int((yc - low) / d)
            near = [k for ox in {-1, 0, 1} for oy in (-1, 0, 1)
                    for k in cells.get(((cx + ox) % ncx, cy + oy), ())]
            dx = x[near] - xc
            dx -= width * np.round(dx / width)
            if np.all(dx * dx + (y[near] - yc) ** 2 >= d * d):
                x[placed], y[placed] = xc, yc
                cells.setdefault((cx, cy), []).append(placed)
                placed, tries = placed + 1, 0
                if placed == n:
                    break
            else:
                tries += 1
                if tries > TRIES:  # not reached below the jamming fraction (constants.py)
                    raise RuntimeError(f"no room for grain {placed} of a deposition after "
                                       f"{TRIES} draws")
    return x, y


def tiled(scene: Scene, bed, copies: int, **changes) -> Scene:
    """An explicit-body scene of `copies` copies of a bed (x, y, fixed: a packed bed's
    centres, y in flow coordinates) side by side, at rest, with `scene`'s physics."""
    x, y, fixed = bed
    width = scene.width
    bodies = [Body(x=float(xi + k * width), y=float(yi), fixed=bool(fi))
              for k in range(copies) for xi, yi, fi in zip(x, y, fixed)]
    return scene.with_bodies(bodies, **{"domain.width": width * copies, "fluid.origin": 0.0,
                                        **changes})


def surface_origin(y: np.ndarray, fixed: np.ndarray, scene: Scene) -> float:
    """Flow origin of a bed scene (docs/model.md, "Fluid"): the mean centre elevation of the
    surface layer after packing, plus `origin_offset` d. The surface layer is taken as
    the columns - 1 highest loose grains, the number the top layer was built with."""
    loose = np.sort(y[~fixed])
    top = loose[-(scene.bed.columns - 1):]
    return float(top.mean() + scene.fluid.origin_offset * scene.particles.diameter)
