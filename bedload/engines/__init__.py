"""Engines behind one interface: each turns a Scene into a run directory.

"native" is the Numba model; "yade" and "liggghts" render the scene from templates/,
run the engine as a subprocess and read its output into the same Result format.
"""

from __future__ import annotations

EXTERNAL = ("yade", "liggghts")


def _module(engine: str):
    from ..errors import BedloadError

    if engine == "yade":
        from . import yade
        return yade
    if engine == "liggghts":
        from . import liggghts
        return liggghts
    raise BedloadError(f"unknown engine '{engine}' (choose native, yade or liggghts)")


def run(scene, engine: str = "native", out=None, force: bool = False,
        overwrite: bool = False, progress: bool = False, mpi: int = 1,
        timeout: float | None = None, **options):
    """Run `scene` with `engine` into directory `out`; returns the Result.

    mpi: LIGGGHTS MPI ranks (mpirun -np) or YADE OpenMP threads; timeout: the engine's
    time limit in s (default: from the number of particle-steps). `progress` is for
    the native model's progress bar; the engines write their log instead. LIGGGHTS takes
    route="fix" (default: the compiled fluid fix, bedload-liggghts) or "deck" (stock
    liggghts, the flow as fitted formulas)."""
    if engine == "native":
        from ..native.run import run_native
        return run_native(scene, out, force=force, overwrite=overwrite, progress=progress,
                          **options)
    from .common import run_engine
    return run_engine(_module(engine), scene, out, force=force, overwrite=overwrite, mpi=mpi,
                      timeout=timeout, **options)


def generate(scene, engine: str, out_dir) -> list:
    """Write the engine's input for `scene` into out_dir (nothing is run); returns the
    paths written."""
    from .common import plan
    return _module(engine).render_inputs(plan(scene), out_dir)


def equivalence(engine: str, scene=None, **options) -> dict:
    """How `engine` treats each element of the model: {element: {treatment, how}} with
    treatment exact | approximated | absent (| unused, where the scene has no such block).
    options: the engine's (LIGGGHTS: route)."""
    return _module(engine).equivalence(scene, **options)


def explain(engine: str, scene=None, **options) -> str:
    """The equivalence table of `engine` as text (resolved for `scene` if given)."""
    from .common import explain as format_table
    module = _module(engine)
    title = module.TITLE + "".join(f", {k} {v}" for k, v in sorted(options.items()))
    return format_table(module.equivalence(scene, **options), title)
