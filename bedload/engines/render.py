"""The engines' inputs rendered from the templates (templates/<engine>/), each file
written atomically and headed by the version and the scene's hash."""

from __future__ import annotations

import io
from pathlib import Path

import jinja2
import numpy as np

from .._version import __version__
from ..errors import EngineError, RunDirError
from ..results import atomic_write
from ..scene import Scene
from .plan import Plan

FLOW_FILE = "flow_table.txt"


def _number(value) -> str:
    """A float as the shortest text that reads back to the same double."""
    return repr(float(value))


def environment() -> jinja2.Environment:
    """Templates ship inside the package (bedload/templates, a link to the top-level
    templates/ in a checkout), so a wheel and an editable install both find them."""
    env = jinja2.Environment(loader=jinja2.PackageLoader("bedload", "templates"),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True)
    env.filters["num"] = _number
    env.filters["g10"] = lambda value: f"{float(value):.10g}"
    return env


def header(engine: str, scene: Scene) -> str:
    """The comment lines every generated file starts with (templates/common/header.j2)."""
    return environment().get_template("common/header.j2").render(
        version=__version__, scene_hash=scene.hash, engine=engine)


def render(engine: str, files: dict, context: dict, out_dir) -> list[Path]:
    """Render templates/<engine>/<template> to out_dir/<name> for each name: template."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise EngineError(f"cannot create {out_dir}: {exc.strerror}") from None
    env = environment()
    scene = context["plan"].scene
    context = dict(context, version=__version__, scene_hash=scene.hash, engine=engine)
    paths = []
    for name, template in files.items():
        path = out_dir / name
        write_input(path, env.get_template(f"{engine}/{template}").render(**context))
        paths.append(path)
    return paths


def write_flow_table(p: Plan, out_dir, engine: str) -> Path:
    """The flow table beside the generated input (YADE's script and LIGGGHTS' fluid fix
    interpolate it): numbers, not text, written by numpy at full precision."""
    table = np.column_stack([p.flow.y, p.flow.table])
    path = Path(out_dir) / FLOW_FILE
    columns = ("# columns: flow elevation (m), U_e (m/s), s_u phi, s_v phi (m/s), gamma, "
               "sqrt(1 - gamma^2), renewal time (s)")
    text = io.StringIO()
    np.savetxt(text, table, fmt="%.17g", header=header(engine, p.scene) + columns, comments="")
    write_input(path, text.getvalue())
    return path


def write_input(path: Path, text: str):
    """An input file of the engine, written atomically: a link planted under its name in
    a run directory is replaced, never written through."""
    try:
        atomic_write(Path(path), lambda fh: fh.write(text.encode()))
    except RunDirError as exc:
        raise EngineError(str(exc)) from None
