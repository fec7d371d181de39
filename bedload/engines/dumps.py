"""The engines' output read into the Result format (bedload.results).

Both engines write LAMMPS-style dump files (one for frames, one for contacts) with the
same column names, so one reader turns either into the native model's frames, contacts
and energy, frame by frame at the steps of the run's schedule (bedload.schedule)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..placement import surface_origin
from ..constants import A3
from ..errors import BlowUpError, EngineError
from ..results import FLUSH_FRAMES, ResultWriter, energy_columns, packing_record
from .plan import Plan

FRAMES_DUMP = "frames.dump"
CONTACTS_DUMP = "contacts.dump"
ORIGIN_FILE = "y_origin.txt"
ORIGIN_TOLERANCE = 1e-9  # m: the engine's flow origin against build.surface_origin
# LAMMPS (and so LIGGGHTS) keeps a periodic image count in 10 bits a dimension of a 32-bit
# integer: ix runs from -512 to 511 and wraps around past either end
IMAGE_PERIOD = 1024


def snapshots(path: Path, rename: dict):
    """The snapshots of a LAMMPS-style dump (atoms or local entries), one at a time, as
    (timestep, {column: array}); column names go through `rename`, then lose a c_/f_/v_
    prefix. A snapshot written twice in a row (a stage boundary) is given once."""
    try:
        fh = open(path)
    except OSError as exc:
        raise EngineError(f"engine output {path} cannot be read: {exc.strerror}") from None
    last = None
    with fh:
        lines = iter(fh)
        try:
            for line in lines:
                if not line.startswith("ITEM: TIMESTEP"):
                    raise ValueError(f"expected 'ITEM: TIMESTEP', read {line[:40]!r}")
                step = int(_next(lines))
                _next(lines)
                count = int(_next(lines))
                line = _next(lines)
                while not line.startswith(("ITEM: ATOMS", "ITEM: ENTRIES")):
                    line = _next(lines)
                names = [_column(n, rename) for n in line.split()[2:]]
                rows = [_next(lines).split() for _ in range(count)]
                data = np.array(rows, dtype=float).reshape(count, len(names))
                if step != last:
                    yield step, {n: data[:, c] for c, n in enumerate(names)}
                last = step
        except ValueError as exc:
            raise EngineError(f"engine output {path} is unreadable: {exc}") from None


def _next(lines) -> str:
    try:
        return next(lines)
    except StopIteration:
        raise ValueError("the last snapshot is cut short") from None


def _column(name: str, rename: dict) -> str:
    name = rename.get(name, name)
    return name[2:] if name[:2] in ("c_", "f_", "v_") else name


@dataclass
class Reader:
    """Turns the dumps of one run into frames, contacts and energy (bedload.results)."""

    plan: Plan
    inertia: float  # the rotational inertia the engine integrates (for the energy)
    # the last frame's image counts as dumped, and the wraps of each since the first
    last_image: np.ndarray | None = field(default=None, init=False)
    wraps: np.ndarray | None = field(default=None, init=False)

    def images(self, ix: np.ndarray) -> np.ndarray:
        """Image counts continued past the engine's wrap-around (IMAGE_PERIOD): a grain
        crosses far fewer than IMAGE_PERIOD / 2 seams between two frames, so a larger
        jump is a wrap. Frames come in order, once (collect)."""
        ix = ix.astype(np.int64)
        if self.last_image is None:
            self.wraps = np.zeros_like(ix)
        else:
            self.wraps -= np.rint((ix - self.last_image) / IMAGE_PERIOD).astype(np.int64)
        self.last_image = ix
        return ix + IMAGE_PERIOD * self.wraps

    def frames(self, snapshot: dict, t: float) -> dict:
        p = self.plan
        order = np.argsort(snapshot["id"])
        col = {k: v[order] for k, v in snapshot.items()}
        n = len(p.bodies)
        ids = col["id"].astype(np.int64) - 1  # dumps count from 1, results from 0
        if not np.array_equal(ids, np.arange(n)):
            raise EngineError(f"frame at t = {t:g} s holds {ids.size} of {n} particles")
        x = col["x"] - p.width * np.floor(col["x"] / p.width)
        cols = dict(t=np.full(n, t), id=ids, x=x,
                    x_unwrapped=col["x"] + self.images(col["ix"]) * p.width,
                    y=col["y"], vx=col["vx"], vy=col["vy"], omega=col["omegaz"],
                    fixed=np.array([o["fixed"] for o in p.bodies]),
                    ncontact=col["ncontact"].astype(np.int64), touched=col["touched"] > 0)
        if p.blocks.fluid:
            cols.update(fdx=col["fdx"], fdy=col["fdy"])
        return cols

    def contacts(self, entries: dict, frame: dict, t: float) -> dict:
        """Contact forces (fx, fy: on i, by j) with fn, fs split as the native model
        does: n from i to j, t = (-n_y, n_x), force on i = -fn n - fs t."""
        i = entries["i"].astype(np.int64) - 1
        j = entries["j"].astype(np.int64) - 1
        fx, fy = entries["fx"], entries["fy"]
        dx = frame["x"][j] - frame["x"][i]
        dx -= self.plan.width * np.round(dx / self.plan.width)
        dy = frame["y"][j] - frame["y"][i]
        dist = np.hypot(dx, dy)
        nx, ny = dx / dist, dy / dist
        nan = np.full(i.size, np.nan)  # the engines' springs have no caps to report
        return dict(t=np.full(i.size, t), i=i, j=j, fn=-(fx * nx + fy * ny),
                    fs=fx * ny - fy * nx, fx=fx, fy=fy, overlap=self.plan.d - dist,
                    e_n=nan, e_s=nan)

    def energy(self, frame: dict, t: float) -> dict:
        return energy_columns(t, frame["vx"], frame["vy"], frame["omega"], frame["fixed"],
                              self.plan.density * A3 * self.plan.d ** 3, self.inertia)


def read_origin(p: Plan, work: Path, packed: dict) -> float:
    """The flow origin: fixed for explicit scenes; for a bed, bedload.placement.surface_origin
    of the packed frame, checked against the value the engine used for its drag."""
    if p.y_origin is not None:
        return p.y_origin
    ours = surface_origin(packed["y"], packed["fixed"], p.scene)
    if not p.blocks.origin:
        return ours
    try:
        theirs = float((work / ORIGIN_FILE).read_text().split()[-1])
    except (OSError, ValueError, IndexError):
        raise EngineError(f"the engine wrote no flow origin ({work / ORIGIN_FILE})") from None
    if abs(theirs - ours) > ORIGIN_TOLERANCE:
        raise EngineError(f"the engine's flow origin {theirs!r} m differs from the packed "
                          f"bed's surface {ours!r} m (bedload.placement.surface_origin)")
    return theirs


def collect(p: Plan, reader: Reader, work: Path, writer: ResultWriter, rename: dict) -> dict:
    """Read the dumps into the writer, frame by frame, flushing a chunk every
    FLUSH_FRAMES frames; returns meta updates (flow origin, packing state)."""
    expected = p.schedule.frame_steps()
    contacts = snapshots(work / CONTACTS_DUMP, rename) if p.blocks.contacts else None
    meta, count = {}, 0
    for step, snap in snapshots(work / FRAMES_DUMP, rename):
        if count >= len(expected) or step != expected[count]:
            raise EngineError(f"engine output {work / FRAMES_DUMP} holds a frame at step "
                              f"{step} where the schedule has "
                              f"{expected[count] if count < len(expected) else 'none'}")
        t = p.schedule.frame_time(step)
        frame = reader.frames(snap, t)
        energy = reader.energy(frame, t)
        state = ("x", "y", "vx", "vy", "omega") + (("fdx", "fdy") if "fdx" in frame else ())
        if not all(np.isfinite(frame[k]).all() for k in state) or \
                not all(np.isfinite(v).all() for v in energy.values()):
            raise BlowUpError(f"the engine's state is not finite at t = {t:.6g} s; "
                              f"reduce time.dt (bedload check)")
        writer.add("frames", frame)
        writer.add("energy", energy)
        if contacts is not None:
            writer.add("contacts", reader.contacts(_entries_at(contacts, step), frame, t))
        if step == p.schedule.n_pack:
            meta.update(_packed(p, reader, work, frame))
        count += 1
        if count % FLUSH_FRAMES == 0:
            writer.flush()
    if count != len(expected):
        raise EngineError(f"engine output {work / FRAMES_DUMP} holds {count} frames, the "
                          f"schedule {len(expected)}")
    return meta


def _entries_at(contacts, step: int) -> dict:
    for at, entries in contacts:
        if at == step:
            return entries
        raise EngineError(f"the contact output has step {at} where the frames have {step}")
    raise EngineError(f"the contact output ends before step {step}")


def _packed(p: Plan, reader: Reader, work: Path, frame: dict) -> dict:
    """Meta of the frame that ends the packing (or starts an explicit scene)."""
    meta = dict(y_origin=read_origin(p, work, frame))
    if p.schedule.n_pack:
        meta["packing"] = packing_record(p.scene.time.packing, reader.energy(frame, 0.0))
    return meta

