"""The report as data: sections of blocks (text, tables, embedded figures, and the
message of an input that is missing), which the templates in templates/report/ render.
Numbers are formatted here, once, so every table writes them alike."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class Cell:
    text: str
    css: str = ""  # "pass", "fail", "warn" colour the cell
    href: str = ""


@dataclass
class Text:
    text: str
    kind: str = "text"


@dataclass
class Table:
    columns: list
    rows: list  # lists of str or Cell
    caption: str = ""
    kind: str = "table"


@dataclass
class Figure:
    png: str  # base64 PNG
    caption: str
    width: int  # pixels
    height: int
    kind: str = "figure"


@dataclass
class Heading:
    """A sub-heading with an anchor of its own (a suite of the cross-check)."""

    text: str
    anchor: str
    kind: str = "heading"


@dataclass
class Details:
    """Blocks folded away under a one-line summary (a long table), opened by a click:
    HTML's own <details>, no script."""

    summary: str
    blocks: list
    kind: str = "details"


@dataclass
class Missing:
    """An input the section needs and does not have, with the command that makes it."""

    what: str
    command: str
    kind: str = "missing"


@dataclass
class Section:
    anchor: str
    title: str
    summary: str  # what the section shows and where it reads it from
    blocks: list = field(default_factory=list)

    def add(self, *blocks):
        self.blocks.extend(b for b in blocks if b is not None)
        return self

    @property
    def has_data(self) -> bool:
        return holds_data(self.blocks)


def holds_data(blocks) -> bool:
    """Whether any of the blocks (or of the folded ones) is a table or a figure."""
    return any(b.kind in ("table", "figure") or (b.kind == "details" and holds_data(b.blocks))
               for b in blocks)


@dataclass
class Check:
    """One row of the dashboard: a verification test, its reference and tolerance, the
    error of each code, and whether every code is within the tolerance."""

    quantity: str
    reference: str
    tolerance: str
    errors: dict  # code -> text
    passed: bool | None  # None: not decided (a code failed to run)
    anchor: str  # the section that shows it
    href: str = ""  # a place within that section, where there is one


def num(x, digits: int = 4) -> str:
    """A number with `digits` significant digits; blank for None, 'nan' kept."""
    if x is None:
        return ""
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    text = f"{x:.{digits}g}"
    return f"{x:.0f}" if "e+" in text and abs(x) < 1e6 else text  # 4000, not 4e+03


def pm(value, err, digits: int = 2) -> str:
    """value ± err, the error to `digits` significant digits and the value to as many
    decimals."""
    if err is None or not math.isfinite(float(err)) or float(err) <= 0:
        return num(value, digits + 2)
    value, err = float(value), float(err)
    if abs(value) >= 1e5 or (value != 0 and abs(value) < 1e-3):
        return f"{value:.{digits + 1}g} ± {err:.{digits}g}"
    decimals = min(max(0, digits - 1 - int(math.floor(math.log10(err)))), 10)
    return f"{value:.{decimals}f} ± {err:.{decimals}f}"


def verdict(passed: bool | None) -> Cell:
    if passed is None:
        return Cell("not decided", "warn")
    return Cell("pass", "pass") if passed else Cell("fail", "fail")
