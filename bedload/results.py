"""The one result format every engine produces.

A run directory holds

    scene.toml        the resolved scene (all defaults filled)
    meta.json         engine, version, steps, dt, wall time, scene hash, status, y_origin
    frames/NNNNNN.npz columns of the saved frames, written in chunks as the run goes
    contacts/...      the contacts at saved frames (when output.contacts)
    energy/...        kinetic energy and maximum speed of the loose grains per frame

Every file is written to a temporary name and renamed, so a killed run leaves only
whole chunks; a half-written temporary file is never read. Chunks store y as the
engine computed it; `y_origin` in meta.json (known once packing ends) turns it into
flow coordinates when the result is read.

Columns (SI units; y from the flow origin once read):
    frames    FRAME_COLUMNS; with a fluid FLUID_COLUMNS, the fluid force on each grain;
              native with output.collisions, `collisions`: the contacts the grain began
              since the previous frame
    contacts  CONTACT_COLUMNS: the pair (i < j), fn and fs in the pair's frame, n from i
              to j and t = (-n_y, n_x), so that the force j exerts on i is
              (fx, fy) = -fn n - fs t and both grains get the torque -(d/2) fs; fn > 0
              pushes the grains apart, fs > 0 opposes a positive sliding rate
              (v_i - v_j).t + (d/2)(omega_i + omega_j). SPRING_COLUMNS: the native
              model's springs e_n, e_s (eqs. 7, 9), where the caps bind; NaN for the
              engines, whose springs have no caps.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from .constants import REST_SPEED
from .errors import RunDirError
from .scene import Scene, load_scene

FRAME_COLUMNS = ("t", "id", "x", "x_unwrapped", "y", "vx", "vy", "omega", "fixed",
                 "ncontact", "touched")
FLUID_COLUMNS = ("fdx", "fdy")
CONTACT_COLUMNS = ("t", "i", "j", "fn", "fs", "fx", "fy", "overlap")
SPRING_COLUMNS = ("e_n", "e_s")
STREAMS = ("frames", "contacts", "energy")
FLUSH_FRAMES = 200  # frames per chunk at most (every engine)
LOCK = ".lock"
CHECKPOINT = "checkpoint.npz"


def energy_columns(t, vx, vy, omega, fixed, mass, inertia) -> dict:
    """The energy stream's row: kinetic energy (translation with added mass, and spin)
    and the top speed of the loose grains."""
    loose = ~np.asarray(fixed, dtype=bool)
    v2 = vx[loose] ** 2 + vy[loose] ** 2
    ke = 0.5 * (mass * v2.sum() + inertia * (omega[loose] ** 2).sum())
    return dict(t=np.array([t]), ke=np.array([float(ke)]),
                vmax=np.array([math.sqrt(v2.max(initial=0.0))]))


def packing_record(duration: float, energy: dict) -> dict:
    """meta.json's `packing`: how the bed ended the packing stage."""
    ke, vmax = float(energy["ke"][0]), float(energy["vmax"][0])
    return dict(duration=duration, ke_final=ke, vmax_final=vmax, at_rest=vmax < REST_SPEED,
                rest_speed=REST_SPEED)


def atomic_write(path: Path, write):
    """Write through write(file) to a temporary name, then rename: readers see the old
    file or the whole new one. A full disk or any write error is a RunDirError, and the
    files already there are untouched."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise RunDirError(f"cannot write {path}: {exc.strerror or exc}; "
                          f"what was written before is intact") from None


def atomic_write_json(path: Path, obj):
    data = (json.dumps(obj, indent=2, sort_keys=True) + "\n").encode()
    atomic_write(path, lambda fh: fh.write(data))


def _stale(lock: Path) -> bool:
    """A lock left by a process that no longer exists (a killed run)."""
    try:
        pid = int(lock.read_text().strip())
    except (FileNotFoundError, ValueError):
        return False
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        pass  # alive, and someone else's
    return False


class ResultWriter:
    """Writes a run directory chunk by chunk. Used by every engine's reader too.

    With resume=True it reopens a run that stopped: `resumed` holds its last checkpoint,
    and chunks written after that checkpoint are removed (the resumed run writes them
    again, identically)."""

    def __init__(self, out, scene: Scene, meta: dict, overwrite: bool = False,
                 resume: bool = False):
        self.dir = Path(out)
        self._lock = None
        self._buffers = {s: [] for s in STREAMS}
        self._counts = {s: 0 for s in STREAMS}
        self.scene = scene
        self.resumed = None
        self._take_lock()
        try:
            if resume:
                self._reopen(scene)
            else:
                self._prepare(overwrite)
                self.meta = dict(meta, scene_hash=scene.hash, status="running")
                text = scene.to_toml().encode()
                atomic_write(self.dir / "scene.toml", lambda fh: fh.write(text))
                self.write_meta()
        except BaseException:
            self._release()
            raise

    def _reopen(self, scene):
        ckpt = self.dir / CHECKPOINT
        if not ckpt.is_file():
            raise RunDirError(f"{self.dir} has no checkpoint to resume from")
        self.meta = _read_meta(self.dir)
        if self.meta.get("scene_hash") != scene.hash:
            raise RunDirError(f"{self.dir} was run with another scene "
                              f"(hash {self.meta.get('scene_hash')}, not {scene.hash})")
        if self.meta.get("status") == "finished":
            raise RunDirError(f"{self.dir} holds a finished run; nothing to resume")
        with np.load(ckpt) as z:
            self.resumed = {k: z[k] for k in z.files}
        for s in STREAMS:
            self._counts[s] = int(self.resumed.pop(f"count_{s}"))
            for chunk in (self.dir / s).glob("[0-9]*.npz"):
                if int(chunk.stem) >= self._counts[s]:
                    chunk.unlink()
        self.write_meta(status="running", resumed=self.meta.get("resumed", 0) + 1)

    def checkpoint(self, state: dict, **extra):
        """Save the state the written chunks end at (call right after flush)."""
        counts = {f"count_{s}": n for s, n in self._counts.items()}
        atomic_write(self.dir / CHECKPOINT, lambda fh: np.savez(fh, **state, **extra, **counts))

    def _take_lock(self):
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise RunDirError(f"cannot create run directory {self.dir}: {exc.strerror}") \
                from None
        if not os.access(self.dir, os.W_OK):
            raise RunDirError(f"run directory {self.dir} is not writable")
        lock = self.dir / LOCK
        if _stale(lock):
            lock.unlink(missing_ok=True)
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            raise RunDirError(f"run directory {self.dir} is in use by another run "
                              f"(process {lock.read_text().strip() or '?'})") from None
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        self._lock = lock

    def _prepare(self, overwrite):
        existing = [s for s in STREAMS if any((self.dir / s).glob("*.npz"))]
        if existing and not overwrite:
            raise RunDirError(f"run directory {self.dir} already holds results; "
                              f"use --overwrite to replace them (or --resume to continue)")
        (self.dir / CHECKPOINT).unlink(missing_ok=True)
        for s in STREAMS:
            (self.dir / s).mkdir(exist_ok=True)
            for old in (self.dir / s).glob("*.npz"):
                old.unlink()

    def _release(self):
        if self._lock is not None:
            self._lock.unlink(missing_ok=True)
            self._lock = None

    def write_meta(self, **updates):
        self.meta.update(updates)
        atomic_write_json(self.dir / "meta.json", self.meta)

    def add(self, stream: str, columns: dict):
        self._buffers[stream].append(columns)

    def flush(self):
        for stream, parts in self._buffers.items():
            if not parts:
                continue
            merged = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
            path = self.dir / stream / f"{self._counts[stream]:06d}.npz"
            atomic_write(path, lambda fh: np.savez(fh, **merged))
            self._counts[stream] += 1
            parts.clear()

    def close(self, status: str, **updates):
        try:
            self.flush()
            self.write_meta(status=status, **updates)
        finally:
            self._release()


def _read_stream(directory: Path, stream: str) -> pd.DataFrame:
    chunks = sorted((directory / stream).glob("[0-9]*.npz"))
    parts = []
    for c in chunks:
        with np.load(c) as z:
            parts.append(pd.DataFrame({k: z[k] for k in z.files}))
    if not parts:
        return pd.DataFrame()
    return pd.concat(parts, ignore_index=True)


def _read_meta(directory: Path) -> dict:
    path = directory / "meta.json"
    if not path.is_file():
        raise RunDirError(f"{directory} is not a run directory (no meta.json)")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        raise RunDirError(f"{path} is damaged (not JSON)") from None


class Result:
    """A run read back: frames, contacts, energy as DataFrames; meta as a dict."""

    def __init__(self, directory):
        self.dir = Path(directory)
        self.meta = _read_meta(self.dir)
        self._cache = {}

    @property
    def scene(self) -> Scene:
        return load_scene(self.dir / "scene.toml")

    def _stream(self, name):
        if name not in self._cache:
            df = _read_stream(self.dir, name)
            if name == "frames" and len(df):
                df["y"] = df["y"] - (self.meta.get("y_origin") or 0.0)
                df["fixed"] = df["fixed"].astype(bool)
                df["touched"] = df["touched"].astype(bool)
            self._cache[name] = df
        return self._cache[name]

    @property
    def frames(self) -> pd.DataFrame:
        return self._stream("frames")

    @property
    def contacts(self) -> pd.DataFrame:
        return self._stream("contacts")

    @property
    def energy(self) -> pd.DataFrame:
        return self._stream("energy")

    def frame(self, t) -> pd.DataFrame:
        """The saved frame nearest to time t."""
        times = self.frames["t"].unique()
        t_near = times[np.abs(times - t).argmin()]
        return self.frames[self.frames["t"] == t_near]


def open_result(directory) -> Result:
    return Result(directory)
