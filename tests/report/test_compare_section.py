"""The report shows the output directory of `bedload compare` (comparison.json, its
figures) in the cross-code section, its verdicts on the dashboard: built from a
comparison that `bedload.crosscheck.compare_runs` itself wrote of two short native runs
(two seeds of one scene) and of a copy of the second with doubled grain velocities.

The bed is that of tests/io/test_compare_cli.py run 1 s: two seeds agree on every judged
quantity there as well; the doubled velocities double q* by the flux, far outside K.
"""

from __future__ import annotations

import json
import shutil

import pytest

import bedload
from bedload import Scene
from bedload.campaign.check import sections_of
from bedload.crosscheck import compare_runs
from bedload.report.build import build_report
from support.results import doubled_velocities

BED = {"fluid.shields": 1.5, "bed.layers": 3, "time.dt": 2e-6, "time.packing": 0.3,
       "time.duration": 1.0, "output.collisions": True}


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    root = tmp_path_factory.mktemp("compared")
    a = bedload.run(Scene().replace(**BED), out=root / "seed1").dir
    b = bedload.run(Scene().replace(**dict(BED, **{"run.seed": 2})), out=root / "seed2").dir
    wrong = doubled_velocities(b, root / "doubled")
    out = root / "comparison"
    compare_runs.write(compare_runs.compare([a, b, wrong]), out)
    return out


def _texts(html):
    sections, _ = sections_of(html)
    return sections, {k: " ".join(s["text"].split()) for k, s in sections.items()}


def test_the_report_shows_a_comparison(comparison, tmp_path):
    html = build_report([comparison], tmp_path / "r.html").read_text()
    assert "Inputs that break the contract" not in html
    sections, text = _texts(html)
    crosscode = text["crosscode"]
    summary = json.loads((comparison / "comparison.json").read_text())
    n = summary["counts"]
    assert "Comparisons of runs (bedload compare)" in crosscode
    assert f"{n['agree']} agree, {n['differ']} differ, {n['shown']} shown" in crosscode
    assert n["differ"] == 2 and ": DIFFER." in crosscode  # q* (flux) and u_p(y)
    seed2, doubled = (str(comparison.parent / n) for n in ("seed2", "doubled"))
    verdict = {(r["run"], r["quantity"]): r["verdict"] for r in summary["records"]}
    assert verdict[seed2, "q* (flux)"] == "agree"
    assert verdict[doubled, "q* (flux)"] == "differ"
    # each record's row on the page with its verdict; the run's own q* in the runs table
    for (run, quantity), v in verdict.items():
        assert f"{run} (native) {quantity} " in crosscode, quantity
    q = next(r for r in summary["runs"] if r["run"] == doubled)
    assert f"{doubled} native 2" in crosscode and f"{q['q_star']:.1f}" in crosscode
    assert sections["crosscode"]["images"] == 2  # transport.png, profiles.png
    # the dashboard: the seed passes, the doubled copy fails on q* by the flux
    dashboard = text["dashboard"]
    assert f"{seed2} against {summary['reference']}" in dashboard
    row = dashboard[dashboard.index(f"{doubled} against"):]
    assert "differ (q* (flux)" in row and " fail " in row[:400]
    row = dashboard[dashboard.index(f"{seed2} against"):]
    assert " 0 differ " in row[:400] and " pass " in row[:400]


def test_a_comparison_of_another_schema_is_named(comparison, tmp_path):
    other = tmp_path / "other"
    shutil.copytree(comparison, other)
    summary = json.loads((other / "comparison.json").read_text())
    (other / "comparison.json").write_text(json.dumps(dict(summary, schema="bedload-compare/0")))
    html = build_report([other, comparison], tmp_path / "r.html").read_text()
    assert "comparison.json: schema bedload-compare/0; this report reads " \
        "bedload-compare/1" in html
    _, text = _texts(html)  # the good one is shown, the other is not
    assert f"Comparison {comparison} " in text["crosscode"]
    assert f"Comparison {other} " not in text["crosscode"]
