"""The cross-code comparisons of `bedload crosscheck` (summary.json, schema
bedload-crosscheck/1): for each suite its counts, the worst error over its tolerance of
each test, quantity, code and law (bedload.formats.worst, the table the
command prints), every record folded away beneath, its figures and CSV tables, and the
comparisons it could not make (its gaps); then the mutation table, and the comparisons of
runs by `bedload compare` (comparison.json, the block of compared.py)."""

from __future__ import annotations

import math

import pandas as pd

from ...formats import STATUSES, worst
from ..cases import shown
from ..figures import from_png, ordered
from ..page import Cell, Check, Details, Heading, Missing, Section, Table, Text, num
from . import compared, stability

ANCHOR = "crosscode"
TITLE = "Cross-code comparisons"
TABLE_ROWS = 200  # rows of a cross-check CSV shown (folded) on the page
STATUS_CSS = {"pass": "pass", "fail": "fail", "info": ""}
RECORD_COLUMNS = (("test", "test"), ("case", "case"), ("quantity", "quantity"),
                  ("code", "code"), ("law", "law"), ("value", "value"),
                  ("reference", "reference"), ("error", "error"), ("tolerance", "tolerance"),
                  ("status", "status"), ("explained_by", "rows bounded"), ("note", "note"))


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "The same setups in the native model, YADE and LIGGGHTS, judged by "
                      "`bedload crosscheck` against exact results and against the native "
                      "model (summary.json): per suite the worst error over its tolerance "
                      "of each test, quantity, code and law ('own': the law the code "
                      "integrates; 'scene': the scene's, where the bounds of the "
                      "equivalence rows that are not exact add to the tolerance; every "
                      "comparison passes or fails, 'info' is a measured value with no "
                      "verdict), "
                      "every record folded beneath, the suite's figures and tables, and "
                      "the comparisons it could not make; then the mutation table, and "
                      "the comparisons of runs made by `bedload compare` "
                      "(comparison.json), where one is given.")
    if not inputs.crosschecks:
        section.add(Missing("cross-check results (summary.json)",
                            "bedload crosscheck --out DIR"))
    for xc in inputs.crosschecks:
        section.add(*_overview(xc, inputs.roots))
        for name, suite in _suites(xc.summary):
            section.add(*_suite(xc, name, suite, inputs.roots))
    section.add(*_mutants(inputs))
    section.add(*compared.blocks(inputs))
    return section


def _mutants(inputs) -> list:
    """The mutation table: each wrong input given to an engine, and the tests it failed."""
    blocks = [Heading("Mutants: the verification verified", f"{ANCHOR}-mutants")]
    if not inputs.mutants:
        return blocks + [Missing("the mutation score (mutants.json)",
                                 "bedload crosscheck --mutants --out DIR")]
    for where, record in inputs.mutants:
        rows = [[r.get("mutant", ""), r.get("what", ""), r.get("engine", ""),
                 ", ".join(r.get("suites", [])),
                 Cell("killed", "pass") if r.get("killed") else Cell("SURVIVED", "fail"),
                 "; ".join(r.get("killed_by", [])[:4])
                 + (f"; ... {len(r['killed_by']) - 4} more" if len(r.get("killed_by", [])) > 4
                    else ""), num(r.get("wall_s"), 3)]
                for r in record["mutants"]]
        blocks.append(Text(f"{shown(where, inputs.roots)}: {record.get('killed', 0)} killed, "
                           f"{record.get('survived', 0)} survived."
                           + "".join(f" Not run: {r.get('mutant')} in {r.get('engine')} "
                                     f"({r.get('why')})."
                                     for r in record.get("not_applicable", []))))
        blocks.append(Table(["mutant", "the engine is given", "engine", "suites", "result",
                             "failed tests", "wall (s)"], rows,
                            "Each mutant runs the quick suites with one engine given the "
                            "wrong input; it is killed when a comparison fails"))
    return blocks


def _suites(summary: dict) -> list:
    return sorted(summary["suites"].items(), key=lambda item: item[1].get("number", 99))


def suite_anchor(xc, name: str, roots) -> str:
    where = "".join(c if c.isalnum() else "-" for c in shown(xc.dir, roots)).strip("-")
    return f"{ANCHOR}-{where}-{name}"


def _overview(xc, roots) -> list:
    s = xc.summary
    versions = s.get("engine_versions", {})
    codes = ", ".join(f"{c} {versions[c]}" if c in versions else c for c in s.get("codes", []))
    counts = s.get("counts", {})
    text = Text(f"{shown(xc.dir, roots)}: bedload {s.get('bedload_version', '?')}, "
                f"{'quick' if s.get('quick') else 'full'} configuration, created "
                f"{s.get('created', '?')}, codes {codes or 'none'}, {num(s.get('wall_s'), 3)} s; "
                + ", ".join(f"{counts.get(k, 0)} {k}" for k in STATUSES)
                + f" records; {'passed' if s.get('passed') else 'FAILED'}.")
    rows = [[Cell(f"{suite.get('number', '')} {name}", href=f"#{suite_anchor(xc, name, roots)}"),
             suite.get("title", ""), ", ".join(ordered(suite.get("codes", []))),
             *[suite.get("counts", {}).get(k, 0) for k in STATUSES], suite.get("cells", 0),
             num(suite.get("wall_s"), 3),
             Cell("passed", "pass") if suite.get("passed") else Cell("failed", "fail")]
            for name, suite in _suites(s)]
    return [text, Text(setup_line(s)),
            Table(["suite", "what", "codes", *STATUSES, "stiffness cells", "wall (s)",
                   "result"], rows, "The suites")]


def setup_line(summary: dict) -> str:
    """Whose setup the suites were built from (summary.json's `setup`, written by
    `bedload crosscheck --scene FILE`; the paper's where it names none), and the suites
    that setup skipped, which are not passed."""
    setup = summary.get("setup") or {}
    who = (f"the scene {setup.get('scene') or '?'} (hash {setup['hash']})"
           if setup.get("hash") else "the paper's (Table 1 and each suite's scenes)")
    skipped = summary.get("skipped") or {}
    return f"Setup: {who}." + "".join(
        f" Skipped, not passed: {name} ({s.get('reason', '')})." for name, s in skipped.items())


def _suite(xc, name: str, suite: dict, roots) -> list:
    records = xc.records[xc.records["suite"] == name] if len(xc.records) else xc.records
    blocks = [Heading(f"Suite {suite.get('number', '')}: {suite.get('title', name)}",
                      suite_anchor(xc, name, roots))]
    counts = suite.get("counts", {})
    blocks.append(Text(", ".join(f"{counts.get(k, 0)} {k}" for k in STATUSES) + " records"
                       + (f", {suite['cells']} stiffness cells (the map: {stability.TITLE} section)"
                          if suite.get("cells") else "")
                       + f"; {num(suite.get('wall_s'), 3)} s."))
    if len(records):
        blocks.append(_worst_table(records))
        blocks.append(Details(f"All {len(records)} records of suite {name}",
                              [_records_table(records)]))
    blocks += _files(xc, suite.get("files", []))
    gaps = [g for g in xc.summary["gaps"] if g.get("suite") == name]
    if gaps:
        blocks.append(Table(["test", "what", "why"],
                            [[g.get("test", ""), g.get("what", ""), g.get("why", "")]
                             for g in gaps], f"Gaps of suite {name}: comparisons that "
                                             f"cannot be made, and why"))
    return blocks


def _worst_table(records: pd.DataFrame) -> Table:
    """The worst error over its tolerance of each test, quantity and law, a column per
    code (coloured by its status); where no tolerance applies, the value itself beside
    its reference."""
    codes = ordered(records["code"])
    keys = ["test", "quantity", "law"]
    rows = []
    for key, g in worst(records).groupby(keys, sort=False):
        of = {r["code"]: r for r in g.to_dict("records")}
        mine = records[(records[keys] == pd.Series(key, index=keys)).all(axis=1)]
        cells = [_worst_cell(of[c], mine[mine["code"] == c]) if c in of else ""
                 for c in codes]
        rows.append([*key, int(g["n"].sum()), *cells,
                     ", ".join(sorted({x for rs in g["rows"] for x in rs}))])
    return Table(["test", "quantity", "law", "records", *codes, "rows bounded"], rows,
                 "Worst error over its tolerance of each test, quantity and law, per code; "
                 "where no tolerance applies, the value (and its reference). 'own': against "
                 "the law the code integrates, 'scene': against the scene's")


def _worst_cell(group: dict, records: pd.DataFrame) -> Cell:
    status = "" if group["status"] == "pass" else f" ({group['status']})"
    text = _ratio(group["ratio"])
    if not text:
        values = records["value"].astype(float)
        text = num(values.iloc[0]) if len(values) == 1 else \
            f"{num(values.min())} .. {num(values.max())}"
        refs = records["reference"].dropna()
        if len(refs) == 1:
            text += f" against {num(refs.iloc[0])}"
    return Cell(text + status, STATUS_CSS[group["status"]])


def _ratio(value) -> str:
    return "" if value is None or math.isnan(value) else num(value, 3)


def _records_table(records: pd.DataFrame) -> Table:
    rows = []
    for r in records.to_dict("records"):
        rows.append([_cell(r.get(key)) if key != "status" else
                     Cell(r["status"], STATUS_CSS.get(r["status"], "")) for key, _ in
                     RECORD_COLUMNS])
    return Table([label for _, label in RECORD_COLUMNS], rows, "")


def _cell(value) -> str:
    if isinstance(value, (list, tuple)):
        return ", ".join(str(v) for v in value)
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return num(value, 5) if isinstance(value, float) else str(value)


def _files(xc, files) -> list:
    """The suite's PNG figures embedded, its CSV tables folded (SVG copies skipped)."""
    blocks = []
    for name in files:
        path = xc.dir / name
        if path.suffix.lower() == ".png":
            if path.is_file():
                blocks.append(from_png(path.read_bytes(), f"{name} (bedload crosscheck)"))
            else:
                blocks.append(Text(f"figure {path} is listed in summary.json but absent"))
        elif path.suffix.lower() == ".csv":
            blocks.append(_csv(path, name))
    return blocks


def _csv(path, name: str):
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        return Text(f"table {path} is unreadable: {exc}")
    more = f", the first {TABLE_ROWS} of {len(table)} rows" if len(table) > TABLE_ROWS else \
        f", {len(table)} rows"
    return Details(f"Table {name}{more}",
                   [Table(list(table.columns), [[_cell(v) for v in row] for row in
                                                table.head(TABLE_ROWS).itertuples(index=False)],
                          name)])


def checks(inputs) -> list:
    """One row per suite, test and quantity of each cross-check: each code's worst error
    over its tolerance (with the bounds of the rows it names) among the records judged,
    and the rows bounded; failed where any record fails. Measured values with no verdict
    ('info') are left to the section."""
    keys = ["suite", "test", "quantity"]
    out = []
    for xc in inputs.crosschecks:
        records = xc.records
        if not len(records):
            continue
        judged = worst(records[records["status"] != "info"], keys + ["code"])
        for key, g in judged.groupby(keys, sort=False):
            rows = records[(records[keys] == pd.Series(key, index=keys)).all(axis=1)]
            errors = {}
            for r in g.to_dict("records"):
                errors[r["code"]] = f"{_ratio(r['ratio']) or '-'} of tol." + \
                    (f"; {r['fail']} fail" if r["fail"] else "") + \
                    (f" (bounds: {', '.join(r['rows'])})" if r["rows"] else "")
            out.append(Check(f"{key[0]}: {key[1]}, {key[2]}", _words(rows, "reference_kind")
                             or "the native model", _words(rows, "tolerance_name"), errors,
                             not g["fail"].sum(), ANCHOR,
                             f"#{suite_anchor(xc, key[0], inputs.roots)}"))
    for _, record in inputs.mutants:
        out.append(Check("mutants: every wrong engine input fails a test",
                         "bedload crosscheck --mutants", "every mutant killed",
                         {"all": f"{record.get('killed', 0)} killed, "
                                 f"{record.get('survived', 0)} survived"},
                         not record.get("survived", 1), ANCHOR, f"#{ANCHOR}-mutants"))
    return out + compared.checks(inputs)


def _words(rows: pd.DataFrame, column: str) -> str:
    """The distinct entries of an optional column of the records, joined."""
    if column not in rows:
        return ""
    return ", ".join(sorted({str(v) for v in rows[column].dropna()}))
