"""A campaign's report against its own tables:

    python tests/check_campaign.py runs/validation

every section holds tables or figures and names no missing input; the dashboard's
work-precision rows are the CSVs' errors at the finest step, falling with dt; the
transport section's q* are the sweeps' transport.csv values; and the cross-check's
counts. tests/report/test_report.py runs it on the short campaign; validation/README.md
on the full one."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).parent))
from report_helpers import sections_of  # noqa: E402

from bedload.report.page import pm  # noqa: E402
from bedload.report.work_precision import observed_order  # noqa: E402

SECTIONS = ("runs", "dashboard", "stability", "work-precision", "equivalence", "crosscode",
            "paper-figures", "transport", "claims", "performance")


def check(campaign: Path) -> list[str]:
    """Assert the report of `campaign` agrees with its tables; lines saying what held."""
    html = (campaign / "report.html").read_text()
    sections, _ = sections_of(html)
    assert tuple(sections) == SECTIONS, tuple(sections)
    said = []
    for name, s in sections.items():
        assert not s["missing"], f"section {name}: {s['missing']}"
        assert s["tables"] + s["images"], f"section {name} is empty"
        said.append(f"{name}: {s['tables']} tables, {s['images']} figures")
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
