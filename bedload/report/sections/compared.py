"""The comparisons of `bedload compare` (comparison.json, schema bedload-compare/1): a
block of the cross-code section (crosscode.py), not a section of its own, since it judges runs of
several codes as the cross-check's sheared suite does. For each output directory: the
verdict and counts, the runs with their q*, every quantity compared with its statistic
and limit, the equivalence rows whose bounds were added and those without a bound, the
warnings, and the figures. Read from the files only: nothing is recomputed."""

from __future__ import annotations

from ..cases import shown
from ..figures import from_png
from ..page import Cell, Check, Heading, Table, Text, num, pm

ANCHOR = "crosscode-compare"
PARENT = "crosscode"  # the section these blocks belong to
VERDICT_CSS = {"agree": "pass", "differ": "fail", "shown": ""}
TOLERANCE = ("q* within {k:g} combined errors plus the rows' bounds; a profile's "
             "chi2/ndof below 1 + 3 sqrt(2/ndof)")


def blocks(inputs) -> list:
    """The blocks of every comparison found; none where there is none (a comparison is
    the user's own, not a stage of the campaign: its absence is not a missing input)."""
    out = []
    for c in inputs.comparisons:
        out += _comparison(c, inputs.roots)
    if out:
        out.insert(0, Heading("Comparisons of runs (bedload compare)", ANCHOR))
    return out


def anchor(c, roots) -> str:
    where = "".join(ch if ch.isalnum() else "-" for ch in shown(c.dir, roots)).strip("-")
    return f"{ANCHOR}-{where}"


def _comparison(c, roots) -> list:
    s = c.summary
    return [Heading(f"Comparison {shown(c.dir, roots)}", anchor(c, roots)),
            Text(_overview(s)), _runs(s), _records(c.records)] + _figures(c)


def _overview(s: dict) -> str:
    """The verdict in words: the counts, the tolerances, the keys allowed to differ."""
    n = s["counts"]
    text = (f"Reference {s['reference']}; {n.get('agree', 0)} agree, "
            f"{n.get('differ', 0)} differ, {n.get('shown', 0)} shown (measured, no "
            f"verdict): {'AGREE' if s['agree'] else 'DIFFER'}. "
            + TOLERANCE.format(k=s.get("k") or 3.0) + ".")
    keys = s.get("differing_keys") or {}
    if keys:
        text += " Scene keys allowed to differ: " + "; ".join(
            f"{k} ({', '.join(map(str, v))})" for k, v in keys.items()) + "."
    given = s.get("row_bounds_given") or {}
    if given:
        text += " Row bounds given (--row-bound): " + ", ".join(
            f"{r} {num(f, 3)}" for r, f in given.items()) + "."
    for w in s.get("warnings") or []:
        text += f" Warning: {w}."
    return text


def _runs(s: dict) -> Table:
    rows = [[r.get("run", ""), r.get("code", ""), num(r.get("seed")),
             f"{num(r.get('t_from'), 3)} .. {num(r.get('t_to'), 3)}",
             pm(r.get("q_star"), r.get("q_star_err")),
             pm(r.get("q_star_crossings"), r.get("q_star_crossings_err")),
             _yes(r.get("stationary")), r.get("collisions") or ""]
            for r in s["runs"]]
    return Table(["run", "code", "seed", "window (s)", "q* (flux)", "q* (seam crossings)",
                  "stationary", "collisions counted"], rows,
                 "The runs compared (the first is the reference)")


def _records(records: list) -> Table:
    rows = [[f"{r['run']} ({r['code']})", r["quantity"], _value(r, "value", "value_err"),
             _value(r, "reference_value", "reference_err"), r.get("measure") or "",
             num(r.get("statistic")), num(r.get("limit")), _rows(r.get("rows")),
             _rows(r.get("unbounded_rows")),
             Cell(r["verdict"], VERDICT_CSS.get(r["verdict"], "")), r.get("note") or ""]
            for r in records]
    return Table(["run (code)", "quantity", "value", "reference", "measure", "statistic",
                  "limit", "rows bounded", "rows without a bound", "verdict", "note"], rows,
                 "Each quantity against the reference (comparison.csv holds the same "
                 "rows, bins.csv every profile bin)")


def _value(r: dict, key: str, err: str) -> str:
    value = r.get(key)
    if value is None or isinstance(value, bool):
        return _yes(value)
    return pm(value, r.get(err)) if r.get(err) is not None else num(value)


def _yes(value) -> str:
    return {True: "yes", False: "no", None: ""}.get(value, str(value))


def _rows(joined) -> str:
    """The rows of a record, written joined by ';' in comparison.json."""
    return ", ".join(x for x in (joined or "").split(";") if x)


def _figures(c) -> list:
    """The PNG figures comparison.json names (their SVG copies left out)."""
    out = []
    for name in c.summary.get("figures") or []:
        path = c.dir / name
        if not name.lower().endswith(".png"):
            continue
        if path.is_file():
            out.append(from_png(path.read_bytes(), f"{name} (bedload compare)"))
        else:
            out.append(Text(f"figure {path} is listed in comparison.json but absent"))
    return out


def checks(inputs) -> list:
    """One dashboard row per run compared with its reference: its counts, the quantities
    that differ and the rows left without a bound; failed where one differs, not decided
    where nothing was judged."""
    out = []
    for c in inputs.comparisons:
        where = shown(c.dir, inputs.roots)
        tolerance = TOLERANCE.format(k=c.summary.get("k") or 3.0)
        for (run, code, ref, ref_code), mine in _pairs(c.records).items():
            judged = [r for r in mine if r["verdict"] in ("agree", "differ")]
            differ = [r["quantity"] for r in judged if r["verdict"] == "differ"]
            unbounded = sorted({x for r in mine for x in _rows(r.get("unbounded_rows"))
                               .split(", ") if x})
            text = f"{len(judged) - len(differ)} agree, {len(differ)} differ" + \
                (f" ({', '.join(differ)})" if differ else "") + \
                (f"; no bound: {', '.join(unbounded)}" if unbounded else "")
            out.append(Check(f"compare {where}: {run} against {ref}", f"{ref} ({ref_code})",
                             tolerance, {code: text}, not differ if judged else None,
                             PARENT, f"#{anchor(c, inputs.roots)}"))
    return out


def _pairs(records: list) -> dict:
    """{(run, code, reference, reference code): its records}, in their order."""
    out = {}
    for r in records:
        out.setdefault((r["run"], r["code"], r["reference"], r["reference_code"]), []).append(r)
    return out

