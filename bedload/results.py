"""The one result format every engine produces.

A run directory holds

    scene.toml        the resolved scene (all defaults filled)
    meta.json         engine, version, steps, dt, wall time (natively with the kernels'
                      compile time and the speed of the steps apart), scene hash, status,
                      y_origin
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

import fcntl
import json
import math
import os
import re
import shutil
import stat
import tempfile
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
ENERGY_COLUMNS = ("t", "ke", "vmax")
STREAMS = ("frames", "contacts", "energy")
REQUIRED = dict(frames=FRAME_COLUMNS, contacts=CONTACT_COLUMNS, energy=ENERGY_COLUMNS)
FLUSH_FRAMES = 200  # frames per chunk at most (every engine)
LOCK = ".lock"
CHECKPOINT = "checkpoint.npz"
META = "meta.json"
SCENE = "scene.toml"
CHUNK = re.compile(r"[0-9]{6,}\.npz")
# what a run, its engine, its analysis and its exports write into a run directory: an
# --overwrite removes all of it, so that nothing of the old run is read with the new
WRITTEN = STREAMS + (CHECKPOINT, META, SCENE, "analysis", "vtk", "frames.lammpstrj",
                     "frames.dump", "contacts.dump", "y_origin.txt", "flow_table.txt",
                     "yade.log", "liggghts.log")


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
    tmp = None
    try:
        # mkstemp: a new name no one can guess, created with O_EXCL, so a file or link
        # planted under a predictable name is never opened, let alone followed
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)  # replaces a link at `path` itself, never its target
    except OSError as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise RunDirError(f"cannot write {path}: {exc.strerror or exc}; "
                          f"what was written before is intact") from None


def atomic_write_json(path: Path, obj):
    data = (json.dumps(obj, indent=2, sort_keys=True) + "\n").encode()
    atomic_write(path, lambda fh: fh.write(data))


def _lock_holder(lock: Path) -> str:
    """The pid a lock file names, for the message only (the OS lock decides)."""
    try:
        text = lock.read_text(errors="replace").strip()
    except OSError:
        return "?"
    return text if text.isdigit() else "?"


def take_lock(directory: Path):
    """An exclusive OS lock (flock) on directory/.lock, or a RunDirError; returns the
    open descriptor, which holds the lock until it is closed. The OS drops the lock of a
    process that dies, so a lock file left behind (a killed run, an empty file from a
    full disk) is taken over, and two processes can never both take it."""
    lock = directory / LOCK
    for _ in range(100):
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise RunDirError(f"cannot open the lock {lock}: {exc.strerror}"
                              + (" (a symbolic link; remove it)" if lock.is_symlink() else "")) \
                from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise RunDirError(f"run directory {directory} is in use by another run "
                              f"(process {_lock_holder(lock)})") from None
        except OSError as exc:
            os.close(fd)
            raise RunDirError(f"cannot lock {lock}: {exc.strerror}") from None
        try:
            same = os.stat(lock, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed the file between our open and our lock: again
    else:
        raise RunDirError(f"cannot lock {lock}: it keeps being replaced")
    try:
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
    except OSError:
        pass  # the pid is for people reading the file; the OS lock is held regardless
    return fd


def _check_real_dir(path: Path):
    """path is absent or a directory of its own, not a link to one elsewhere."""
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        raise RunDirError(f"{path} is not a directory of the run (a symbolic link or a "
                          f"file); refusing to write through it")


def _remove(path: Path):
    """Remove a file, a link (never what it points to) or a tree, without following
    links."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    try:
        if stat.S_ISDIR(mode):
            shutil.rmtree(path)  # does not follow links inside the tree
        else:
            path.unlink()
    except OSError as exc:
        raise RunDirError(f"cannot remove {path}: {exc.strerror}") from None


def _plain_name(name) -> bool:
    return isinstance(name, str) and name not in ("", ".", "..") and "/" not in name \
        and "\0" not in name


class ResultWriter:
    """Writes a run directory chunk by chunk. Used by every engine's reader too.

    With resume=True it reopens a run that stopped: `resumed` holds its last checkpoint,
    and chunks written after that checkpoint are removed (the resumed run writes them
    again, identically)."""

    def __init__(self, out, scene: Scene, meta: dict, overwrite: bool = False,
                 resume: bool = False):
        self.dir = Path(out)
        self._lock = None
        self._lock_fd = None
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
                # meta.json first: from here on the folder is a run directory, which a
                # rerun with --overwrite may clear
                self.write_meta()
                text = scene.to_toml().encode()
                atomic_write(self.dir / SCENE, lambda fh: fh.write(text))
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
        self.resumed = read_npz(ckpt)
        for s in STREAMS:
            _check_real_dir(self.dir / s)
            count = self.resumed.pop(f"count_{s}", None)
            if count is None or count.shape != () or count.dtype.kind not in "iu" \
                    or not 0 <= int(count) <= 10**9:
                raise RunDirError(f"{ckpt} is damaged: count_{s} is missing or not a "
                                  f"chunk count")
            self._counts[s] = int(count)
            chunks = chunk_files(self.dir, s)
            if len(chunks) < self._counts[s]:
                raise RunDirError(f"{ckpt} counts {self._counts[s]} {s} chunks; "
                                  f"{self.dir / s} holds {len(chunks)}")

    def continue_resumed(self):
        """Once the caller has checked the checkpoint: remove the chunks written after
        it and mark the run running again. Until then the directory is as it was."""
        for s in STREAMS:
            for chunk in chunk_files(self.dir, s)[self._counts[s]:]:
                _remove(chunk)
        self.write_meta(status="running", resumed=self.meta.get("resumed", 0) + 1)

    def abandon(self):
        """Release the directory without writing anything (a refused resume)."""
        self._release()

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
        self._lock_fd = take_lock(self.dir)
        self._lock = self.dir / LOCK

    def _prepare(self, overwrite):
        """Clear what an earlier run wrote here (results, analysis, exports, engine
        files); a folder that holds anything else is the user's and is refused."""
        names = {p.name for p in self.dir.iterdir()} - {LOCK}
        names = {n for n in names if not (n.startswith(".") and n.endswith(".tmp"))}
        is_run = (self.dir / META).is_file() and not (self.dir / META).is_symlink()
        if names and not is_run:
            shown = ", ".join(repr(n) for n in sorted(names)[:3])
            raise RunDirError(f"{self.dir} is not empty and not a run directory (it holds "
                              f"{shown}{', ...' if len(names) > 3 else ''}); give a new or "
                              f"empty folder")
        existing = [s for s in STREAMS if (self.dir / s).is_symlink()
                    or ((self.dir / s).is_dir() and any((self.dir / s).iterdir()))]
        if existing and not overwrite:
            raise RunDirError(f"run directory {self.dir} already holds results; "
                              f"use --overwrite to replace them (or --resume to continue)")
        written = set(WRITTEN)
        if is_run:
            try:
                old = _read_meta(self.dir)
            except RunDirError:
                old = {}
            listed = old.get("inputs", [])
            written |= {n for n in (listed if isinstance(listed, list) else [])
                        if _plain_name(n)}
            if _plain_name(old.get("log")):
                written.add(old["log"])
        for name in sorted(written):
            _remove(self.dir / name)
        for s in STREAMS:
            (self.dir / s).mkdir()

    def _release(self):
        if self._lock is not None:
            self._lock.unlink(missing_ok=True)
            self._lock = None
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # unlinked first: a waiter that locks it sees it gone
            self._lock_fd = None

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


def chunk_files(directory: Path, stream: str) -> list[Path]:
    """The chunks of a stream in order. Anything else named *.npz there (a stray or
    renamed file) is a RunDirError, as is a gap in the numbering: a run writes 000000,
    000001, ... and nothing else; temporary files start with a dot."""
    folder = directory / stream
    if folder.is_symlink():
        raise RunDirError(f"{folder} is a symbolic link, not the run's own folder")
    if not folder.is_dir():
        return []
    chunks = []
    for path in folder.iterdir():
        if path.name.startswith(".") or not path.name.endswith(".npz"):
            continue
        if not CHUNK.fullmatch(path.name):
            raise RunDirError(f"{path} is not a chunk of the run (chunks are named "
                              f"000000.npz, 000001.npz, ...); remove or rename it")
        chunks.append((int(path.name[:-4]), path))
    chunks.sort()
    for k, (number, path) in enumerate(chunks):
        if number != k:
            raise RunDirError(f"{path}: chunk {number} where chunk {k} should be (a chunk is "
                              f"missing or doubled)")
    return [p for _, p in chunks]


def read_npz(path: Path) -> dict:
    """Every array of an .npz file, or a RunDirError naming the file and the damage."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except OSError as exc:
        raise RunDirError(f"cannot read {path}: {exc.strerror or exc}") from None
    except Exception as exc:  # noqa: BLE001 - whatever the parser trips on is damage
        raise RunDirError(f"{path} is damaged ({type(exc).__name__}: "
                          f"{str(exc)[:80] or 'unreadable'})") from None


def _read_stream(directory: Path, stream: str) -> pd.DataFrame:
    parts, columns = [], None
    for c in chunk_files(directory, stream):
        data = read_npz(c)
        missing = [k for k in REQUIRED[stream] if k not in data]
        if missing:
            raise RunDirError(f"{c} is damaged: no column {', '.join(missing)}")
        if columns is None:
            columns = set(data)
        elif set(data) != columns:
            raise RunDirError(f"{c} has the columns {', '.join(sorted(data))}, the chunks "
                              f"before it {', '.join(sorted(columns))}")
        lengths = {a.shape for a in data.values()}
        bad = [k for k, a in data.items() if a.ndim != 1 or a.dtype.kind not in "biuf"]
        if bad or len(lengths) != 1:
            raise RunDirError(f"{c} is damaged: column {(bad or sorted(data))[0]} is not a "
                              f"numeric column of the chunk's length")
        parts.append(pd.DataFrame(data))
    if not parts:
        return pd.DataFrame()
    return pd.concat(parts, ignore_index=True)


def _real(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


# meta.json keys that are read back as numbers: what each must be
META_NUMBERS = dict(y_origin="a finite number or null", dt="a positive number",
                    steps="a whole number >= 0", n_particles="a whole number >= 1")


def _check_meta(path: Path, meta) -> dict:
    if not isinstance(meta, dict):
        raise RunDirError(f"{path} is damaged: not a JSON object")
    for key, what in META_NUMBERS.items():
        if key not in meta or (key == "y_origin" and meta[key] is None):
            continue
        v = meta[key]
        ok = _real(v) and {"dt": lambda: v > 0,
                           "steps": lambda: isinstance(v, int) and v >= 0,
                           "n_particles": lambda: isinstance(v, int) and v >= 1}.get(
            key, lambda: True)()
        if not ok:
            raise RunDirError(f"{path} is damaged: {key!r} is {str(v)[:40]!r}, not {what}")
    for key in ("status", "engine", "scene_hash"):
        if key in meta and not isinstance(meta[key], str):
            raise RunDirError(f"{path} is damaged: {key!r} is not a string")
    return meta


def _read_meta(directory: Path) -> dict:
    path = directory / META
    if not path.is_file():
        raise RunDirError(f"{directory} is not a run directory (no meta.json)")
    try:
        text = path.read_bytes().decode("utf-8")
        return _check_meta(path, json.loads(text))
    except OSError as exc:
        raise RunDirError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise RunDirError(f"{path} is damaged (not UTF-8 text)") from None
    except (json.JSONDecodeError, RecursionError):
        raise RunDirError(f"{path} is damaged (not JSON)") from None


class Result:
    """A run read back: frames, contacts, energy as DataFrames; meta as a dict."""

    def __init__(self, directory):
        self.dir = Path(directory)
        self.meta = _read_meta(self.dir)
        self._cache = {}

    @property
    def scene(self) -> Scene:
        return load_scene(self.dir / SCENE)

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
