"""Section 6, the cross-code comparisons of `bedload crosscheck`: its summary.json table
of comparisons, suite by suite, and the figures and CSV tables it wrote beside it."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..cases import groups, shown
from ..figures import from_png
from ..page import Check, Missing, Section, Table, Text, num, verdict

ANCHOR = "crosscode"
TABLE_ROWS = 40  # rows of a crosscheck CSV shown on the page


def build(inputs) -> Section:
    section = Section(ANCHOR, "Cross-code comparisons",
                      "The same setup in the native model, YADE and LIGGGHTS, compared by "
                      "`bedload crosscheck` (summary.json, its figures and CSV tables): each "
                      "comparison with its tolerance, and where a difference comes from the "
                      "equivalence table, the row that explains it.")
    if not inputs.crosschecks:
        return section.add(Missing("cross-check results (summary.json)",
                                   "bedload crosscheck --out DIR"))
    for where, summary in inputs.crosschecks:
        comparisons = summary["comparisons"]
        codes = sorted({c for comp in comparisons for c in comp["values"]})
        section.add(Text(f"{shown(where, inputs.roots)}: {len(comparisons)} comparisons, "
                         f"codes {', '.join(codes) or 'none'}"
                         + (f", {num(summary['wall_s'], 3)} s" if "wall_s" in summary else "")
                         + (" (quick)" if summary.get("quick") else "")))
        for suite, rows in groups(comparisons, lambda c: c["suite"]).items():
            section.add(Table(
                ["comparison", "quantity", "reference", "tolerance", *codes, "result",
                 "explained by"],
                [[c["name"], c["quantity"], num(c.get("reference")), num(c.get("tolerance")),
                  *[num(c["values"].get(code)) for code in codes], verdict(c["pass"]),
                  "; ".join(x for x in (c.get("equivalence_row", ""), c.get("reason", ""))
                            if x)] for c in rows], f"Suite {suite}"))
        section.add(*_figures(where, summary), *_tables(where, summary))
    return section


def _figures(where: Path, summary: dict) -> list:
    listed = summary.get("figures") or [{"file": p.name, "caption": p.stem}
                                        for p in sorted(where.glob("*.png"))]
    blocks = []
    for item in listed:
        path = where / item["file"]
        if path.suffix.lower() != ".png" or not path.is_file():
            blocks.append(Text(f"figure {path} is listed in summary.json but is not a PNG "
                               f"file there"))
            continue
        blocks.append(from_png(path.read_bytes(), item.get("caption", path.stem)))
    return blocks


def _tables(where: Path, summary: dict) -> list:
    blocks = []
    for item in summary.get("tables", []):
        try:
            table = pd.read_csv(where / item["file"])
        except (OSError, ValueError) as exc:
            blocks.append(Text(f"table {where / item['file']} is unreadable: {exc}"))
            continue
        more = f" (first {TABLE_ROWS} of {len(table)} rows)" if len(table) > TABLE_ROWS else ""
        blocks.append(Table(list(table.columns),
                            [[num(v) if isinstance(v, float) else str(v) for v in row]
                             for row in table.head(TABLE_ROWS).itertuples(index=False)],
                            item.get("caption", item["file"]) + more))
    return blocks


def checks(inputs) -> list:
    out = []
    for _, summary in inputs.crosschecks:
        for c in summary["comparisons"]:
            errors = c.get("errors") or c["values"]
            out.append(Check(f"{c['suite']}: {c['name']} ({c['quantity']})",
                             num(c.get("reference")) or "between the codes",
                             num(c.get("tolerance")),
                             {code: num(v, 3) for code, v in errors.items()},
                             bool(c["pass"]), ANCHOR))
    return out
