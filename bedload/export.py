"""Export a result for the usual viewers: a LAMMPS text dump (OVITO) or legacy VTK
polydata, one file per frame with a .series index (ParaView). z = 0: the motion is planar."""

from __future__ import annotations

import io
import json

import numpy as np

from .errors import BedloadError, RunDirError
from .results import Result, atomic_write

LAMMPS_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "omegaz")


def write(result: Result, fmt: str):
    if fmt == "lammps":
        return write_lammps(result)
    if fmt == "vtk":
        return write_vtk(result)
    raise BedloadError(f"unknown export format '{fmt}' (choose lammps or vtk)")


def _text(path, write):
    """Write text through write(fh) atomically: a full or read-only disk is one
    RunDirError naming the file, and no half-written export is left under its name."""
    def binary(fh):
        text = io.TextIOWrapper(fh, encoding="ascii", write_through=True)
        write(text)
        text.flush()
        text.detach()
    atomic_write(path, binary)


def _frames(result: Result):
    frames = result.frames
    if frames.empty:
        raise BedloadError(f"{result.dir} holds no frames to export")
    return frames.groupby("t", sort=True)


def write_lammps(result: Result):
    """`dump custom`-style text; type 1 loose, 2 fixed; step = round(t / dt)."""
    path = result.dir / "frames.lammpstrj"
    d = result.scene.particles.diameter
    width = result.scene.width
    dt = result.meta["dt"]
    frames = _frames(result)

    def write_all(fh):
        for t, f in frames:
            n = len(f)
            ylo, yhi = f["y"].min() - d, f["y"].max() + d
            fh.write(f"ITEM: TIMESTEP\n{round(t / dt)}\nITEM: NUMBER OF ATOMS\n{n}\n"
                     f"ITEM: BOX BOUNDS pp ff pp\n0 {width!r}\n{ylo!r} {yhi!r}\n"
                     f"{-d / 2!r} {d / 2!r}\nITEM: ATOMS {' '.join(LAMMPS_COLUMNS)}\n")
            table = np.column_stack([f["id"], 1 + f["fixed"].astype(int), f["x"], f["y"],
                                     np.zeros(n), f["vx"], f["vy"], np.zeros(n),
                                     np.full(n, d / 2), f["omega"]])
            np.savetxt(fh, table, fmt=["%d", "%d"] + ["%.9g"] * 8)
    _text(path, write_all)
    return path


def write_vtk(result: Result):
    """Legacy ASCII VTK polydata per frame plus frames.vtk.series for ParaView."""
    folder = result.dir / "vtk"
    if folder.is_symlink():
        raise RunDirError(f"{folder} is a symbolic link; refusing to write through it")
    try:
        folder.mkdir(exist_ok=True)
    except OSError as exc:
        raise RunDirError(f"cannot create {folder}: {exc.strerror}") from None
    d = result.scene.particles.diameter
    entries = []
    for k, (t, f) in enumerate(_frames(result)):
        name = f"frame_{k:06d}.vtk"
        n = len(f)

        def write_frame(fh, t=t, f=f, n=n):
            fh.write(f"# vtk DataFile Version 3.0\nbedload t={t!r}\nASCII\nDATASET POLYDATA\n"
                     f"POINTS {n} double\n")
            np.savetxt(fh, np.column_stack([f["x"], f["y"], np.zeros(n)]), fmt="%.9g")
            fh.write(f"VERTICES {n} {2 * n}\n")
            np.savetxt(fh, np.column_stack([np.ones(n, int), np.arange(n)]), fmt="%d")
            fh.write(f"POINT_DATA {n}\nSCALARS id int 1\nLOOKUP_TABLE default\n")
            np.savetxt(fh, f["id"].to_numpy(), fmt="%d")
            fh.write("SCALARS radius double 1\nLOOKUP_TABLE default\n")
            np.savetxt(fh, np.full(n, d / 2), fmt="%.9g")
            fh.write("SCALARS fixed int 1\nLOOKUP_TABLE default\n")
            np.savetxt(fh, f["fixed"].astype(int).to_numpy(), fmt="%d")
            fh.write("VECTORS velocity double\n")
            np.savetxt(fh, np.column_stack([f["vx"], f["vy"], np.zeros(n)]), fmt="%.9g")
        _text(folder / name, write_frame)
        entries.append({"name": name, "time": float(t)})
    series = folder / "frames.vtk.series"
    index = json.dumps({"file-series-version": "1.0", "files": entries}, indent=1)
    _text(series, lambda fh: fh.write(index))
    return series
