"""Engines behind one interface: each turns a Scene into a run directory.

Every engine is a module registered in ENGINES that declares NAME, OPTIONS (the keyword
options its `run` takes, each with its meaning) and `run(scene, out, force, overwrite,
progress, **options)`. "native" is the Numba model; "yade" and "liggghts" render the
scene from templates/, run the engine as a subprocess and read its output into the same
Result format. An option an engine does not declare is an error, never ignored.
"""

from __future__ import annotations

import importlib

NATIVE = "native"  # the model itself: the reference of every cross-code comparison
ENGINES = {NATIVE: "bedload.native.run", "yade": "bedload.engines.yade",
           "liggghts": "bedload.engines.liggghts"}
NAMES = tuple(ENGINES)  # the order in which every output lists the codes
EXTERNAL = tuple(name for name in NAMES if name != NATIVE)
# each code's colour and marker in every figure (the cross-check's and the report's)
STYLE = {NATIVE: dict(color="tab:blue", marker="o"),
         "yade": dict(color="tab:orange", marker="s"),
         "liggghts": dict(color="tab:green", marker="^")}
UNKNOWN_STYLE = dict(color="tab:gray", marker="x")


def style(code: str) -> dict:
    """The colour and marker of `code` in a figure."""
    return dict(STYLE.get(code, UNKNOWN_STYLE))


def engine_module(name: str):
    """The module of engine `name`."""
    from ..errors import BedloadError

    if name not in ENGINES:
        raise BedloadError(f"unknown engine '{name}' (choose {', '.join(ENGINES)})")
    return importlib.import_module(ENGINES[name])


def run(scene, engine: str = "native", out=None, force: bool = False,
        overwrite: bool = False, progress: bool = False, **options):
    """Run `scene` with `engine` into directory `out`; returns the Result.

    options: what the engine declares in its OPTIONS (native: threads, resume; yade:
    threads, timeout; liggghts: mpi, timeout, route). `progress` shows the native
    model's progress bar; the engines write their log instead."""
    from ..errors import BedloadError

    module = engine_module(engine)
    unknown = sorted(set(options) - set(module.OPTIONS))
    if unknown:
        raise BedloadError(f"engine '{engine}' has no option {', '.join(unknown)} "
                           f"(its options: {', '.join(module.OPTIONS)})")
    return module.run(scene, out, force=force, overwrite=overwrite, progress=progress,
                      **options)


def generate(scene, engine: str, out_dir) -> list:
    """Write the engine's input for `scene` into out_dir (nothing is run); returns the
    paths written."""
    from .plan import plan
    return _external(engine).render_inputs(plan(scene), out_dir)


def equivalence(engine: str, scene=None, **options) -> dict:
    """How `engine` treats each element of the model: {element: {treatment, how}} with
    treatment exact | approximated | absent (| unused, where the scene has no such block).
    options: the engine's that decide rows (LIGGGHTS: route)."""
    return _external(engine).equivalence(scene, **options)


def explain(engine: str, scene=None, **options) -> str:
    """The equivalence table of `engine` as text (resolved for `scene` if given)."""
    from .tables import explain as format_table
    module = _external(engine)
    title = module.TITLE + "".join(f", {k} {v}" for k, v in sorted(options.items()))
    return format_table(module.equivalence(scene, **options), title)


def normal_rule(code: str, scene) -> str:
    """The normal rule `code` integrates for `scene`: the native model, being the model,
    the scene's; an engine the one its module declares (NORMAL_RULE, its equivalence row
    no_tension)."""
    return scene.contact.normal_rule if code == NATIVE else _external(code).NORMAL_RULE


def inertia(code: str, scene) -> float:
    """The rotational inertia `code` integrates for `scene`'s grains: the native model
    the scene's; an engine what its module's `inertia` says (its row inertia)."""
    if code == NATIVE:
        return scene.inertia
    from .plan import plan
    return _external(code).inertia(plan(scene))


def velocity_shift(code: str) -> float:
    """The part of a step by which a velocity `code` saves at t lies after the leapfrog's
    v(t - dt/2), the native model's (an engine's VELOCITY_SHIFT, its row integrator)."""
    return 0.0 if code == NATIVE else _external(code).VELOCITY_SHIFT


def equivalence_rows() -> tuple:
    """The elements of the model an equivalence table has a row for (every engine's has
    the same rows), in the first engine's order."""
    return tuple(_external(EXTERNAL[0]).EQUIVALENCE)


def _external(name: str):
    from ..errors import BedloadError

    if name not in EXTERNAL:
        raise BedloadError(f"unknown engine '{name}' (choose {' or '.join(EXTERNAL)})")
    return engine_module(name)
