"""A campaign's report against its own tables:

    python -m bedload.campaign.check runs/validation

the page's sections are the report's, in its order (bedload.report.sections.ANCHORS);
every section holds tables or figures and names no missing input but the output of a
named stage the campaign did not run (a block that says `bedload validate --only
STAGE` for a stage its campaign.json does not list); the dashboard's
work-precision rows are the CSVs' errors at the finest step, falling with dt; the
transport section's q* are the sweeps' transport.csv values; and the cross-check's
counts. tests/report/test_report.py runs it on the short campaign; validation/README.md
on the full one."""

from __future__ import annotations

import json
import sys
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd

from ..report.page import pm
from .stages import STAGES
from ..report.sections import ANCHORS as SECTIONS
from ..report.sections.work_precision import observed_order


class _Sections(HTMLParser):
    """What each <section> of the report holds: its heading, tables, images,
    missing-input messages (what, command) and its text."""

    def __init__(self):
        super().__init__()
        self.sections, self._current = {}, None
        self._field = None  # "what" or "command" of a missing block being read
        self._heading = False  # inside a section's <h2>
        self.links = []  # every src and href of the page

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("src", "href"):
            if key in attrs:
                self.links.append(attrs[key])
        if tag == "section":
            self._current = dict(id=attrs.get("id"), heading="", tables=0, images=0,
                                 missing=[], text="")
            self.sections[attrs.get("id")] = self._current
        elif self._current is not None:
            self._heading = self._heading or tag == "h2"
            if tag in ("td", "th", "p", "li", "caption", "figcaption"):
                self._current["text"] += " "  # cells read apart
            if tag == "table":
                self._current["tables"] += 1
            elif tag == "img":
                self._current["images"] += 1
            elif tag == "div" and attrs.get("class") == "missing":
                self._current["missing"].append(dict(what="", command=""))
                self._field = "what"
            elif tag == "code" and self._field:
                self._field = "command"

    def handle_endtag(self, tag):
        if tag == "section":
            self._current = None
        elif tag == "div":
            self._field = None
        elif tag == "h2":
            self._heading = False

    def handle_data(self, data):
        if self._current is None:
            return
        self._current["text"] += data
        if self._heading:
            self._current["heading"] += data
        if self._field:
            self._current["missing"][-1][self._field] += data


def sections_of(html: str):
    """({section id: its contents}, [every src and href]) of a report page."""
    parser = _Sections()
    parser.feed(html)
    return parser.sections, parser.links


def check(campaign: Path) -> list[str]:
    """Assert the report of `campaign` agrees with its tables; lines saying what held."""
    html = (campaign / "report.html").read_text()
    sections, _ = sections_of(html)
    assert tuple(sections) == SECTIONS, tuple(sections)
    ran = {s["name"] for s in json.loads((campaign / "campaign.json").read_text())["stages"]}
    not_run = {f"bedload validate --only {stage}": stage for stage in STAGES
               if stage not in ran}
    said = []
    for name, s in sections.items():
        missing = [m for m in s["missing"] if m["command"].strip() not in not_run]
        assert not missing, f"section {name}: {missing}"
        # a section of a stage not run holds its block alone
        assert s["tables"] + s["images"] or s["missing"], f"section {name} is empty"
        said.append(f"{name}: {s['tables']} tables, {s['images']} figures" + "".join(
            f"; stage {not_run[m['command'].strip()]} not run (the block says how)"
            for m in s["missing"] if m not in missing))
    assert "Inputs that break the contract" not in html
    text = {k: " ".join(s["text"].split()) for k, s in sections.items()}
    wp = pd.concat([pd.read_csv(p) for p in campaign.glob("work_precision/*/*.csv")])
    ok = wp[wp["status"] == "ok"]
    for (quantity, code), g in ok.groupby(["quantity", "code"]):
        finest = g.loc[g["dt"].idxmin()]
        assert f"{finest['error']:.2g} (dt {finest['dt']:.2g})" in text["dashboard"], \
            (quantity, code)
        if not quantity.startswith("fixed-row load"):  # a static balance: no order in dt
            assert observed_order(g["dt"], g["error"]) > 0.8, (quantity, code)
    said.append(f"dashboard: {len(ok)} work-precision rows as in the CSVs")
    for path in sorted(campaign.glob("sweep/*/transport.csv")):
        moving = pd.read_csv(path).query("q_star > 0.1")
        for r in moving.itertuples():
            assert pm(r.q_star, r.q_star_err) in text["transport"], (path, r.engine, r.case)
        said.append(f"transport: the {len(moving)} moving cases of {path.parent.name}")
    summary = campaign / "crosscheck" / "summary.json"
    if summary.exists():
        cc = json.loads(summary.read_text())
        counts = {k: sum(s["counts"][k] for s in cc["suites"].values())
                  for k in ("pass", "fail", "info")}
        said.append(f"crosscheck: {counts}, {len(cc['cells'])} stiffness cells")
    return said


if __name__ == "__main__":
    for line in check(Path(sys.argv[1])):
        print(line)
