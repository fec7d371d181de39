"""Figures of the report: matplotlib, drawn off-screen and embedded as base64 PNG, with
each code in its colour and marker (bedload.engines.style) throughout the page."""

from __future__ import annotations

import base64
import io

from matplotlib.ticker import LogFormatter, NullFormatter

from ..analysis.figures import subplots
from ..engines import NAMES, style  # noqa: F401  (the sections draw each code with it)
from .page import Figure

DPI = 90


def ordered(codes) -> list:
    """The distinct codes of `codes`: the engines' in the registry's order, then any
    other."""
    present = set(codes)
    return [c for c in NAMES if c in present] + sorted(present - set(NAMES))


def rank(code: str) -> int:
    """Where `code` comes in the registry's order (any other code after them)."""
    return NAMES.index(code) if code in NAMES else len(NAMES)


def embed(fig, caption: str) -> Figure:
    """The figure as an embedded PNG block."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight")
    return from_png(buffer.getvalue(), caption)


def draw(function, *args, caption: str, **kwargs) -> Figure:
    """A figure function of bedload.analysis.figures (which saves to the path or file
    object after its arguments) as an embedded PNG block."""
    buffer = io.BytesIO()
    function(*args, buffer, **kwargs)
    return from_png(buffer.getvalue(), caption)


def from_png(png: bytes, caption: str) -> Figure:
    """PNG bytes as an embedded block."""
    # width and height from the PNG header (the IHDR chunk), so the page reserves the space
    return Figure(png=base64.b64encode(png).decode("ascii"), caption=caption,
                  width=int.from_bytes(png[16:20], "big"),
                  height=int.from_bytes(png[20:24], "big"))


def panels(count: int, width: float = 3.2, height: float = 4.0, **kwargs):
    """A row of `count` panels (at least one)."""
    fig, axes = subplots(1, max(count, 1), figsize=(width * max(count, 1), height),
                         squeeze=False, **kwargs)
    return fig, list(axes[0])


def at_least_a_decade(ax):
    """Widen both log axes to a decade at least around their data, so that the ticks
    are labelled decades and not crowded minor ticks. Call it last: a later loglog
    resets the labels."""
    for get, set_ in ((ax.get_xlim, ax.set_xlim), (ax.get_ylim, ax.set_ylim)):
        lo, hi = get()
        if lo > 0 and hi / lo < 10.0:
            centre = (lo * hi) ** 0.5
            set_(centre / 10**0.5, centre * 10**0.5)
    for axis in (ax.xaxis, ax.yaxis):  # plain labels: mathtext costs a tenth of a second
        axis.set_major_formatter(LogFormatter(labelOnlyBase=True))
        axis.set_minor_formatter(NullFormatter())
