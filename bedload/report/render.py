"""Renders the sections into one self-contained HTML page (templates/report/): the CSS
inline, the figures embedded as base64 PNG, no script and nothing fetched."""

from __future__ import annotations

import datetime

import jinja2

from .._version import __version__
from .cases import shown


def environment() -> jinja2.Environment:
    """The report's templates ship inside the package (bedload/templates, a link to the
    top-level templates/), found as the engines' templates are."""
    return jinja2.Environment(loader=jinja2.PackageLoader("bedload", "templates"),
                              undefined=jinja2.StrictUndefined, autoescape=True,
                              trim_blocks=True, lstrip_blocks=True)


def render(sections, inputs) -> str:
    return environment().get_template("report/page.html.j2").render(
        sections=sections, version=__version__,
        built=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        roots=[shown(r, inputs.roots) for r in inputs.roots], problems=inputs.problems)
