"""Engines behind one interface: each turns a Scene into a run directory."""

from __future__ import annotations


def run(scene, engine: str = "native", out=None, force: bool = False,
        overwrite: bool = False, progress: bool = False, **options):
    """Run `scene` with `engine` into directory `out`; returns the Result."""
    from ..errors import BedloadError

    if engine == "native":
        from ..native.run import run_native
        return run_native(scene, out, force=force, overwrite=overwrite, progress=progress,
                          **options)
    raise BedloadError(f"unknown engine '{engine}' (choose native, yade or liggghts)")
