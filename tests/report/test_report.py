"""The validation report (bedload.report): built from the short campaign (`bedload validate
--quick`, every producer run as a user runs it), every section holds data and none says
an input is missing; the page reads the input contract of docs/report.md (constructed
analysis and cross-check outputs in the producers' own layout and schema show up as
given); it is self-contained; and a real headless browser renders it, loads every image
and logs no error.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from bedload.campaign.check import check, sections_of  # noqa: E402
from bedload.campaign.stages import load_campaign  # noqa: E402
from bedload.cli import main  # noqa: E402
from bedload.formats import CROSSCHECK_SCHEMA as SCHEMA  # noqa: E402
from bedload.report.build import build_report  # noqa: E402
from bedload.report.sections import ANCHORS, ORDER  # noqa: E402
from support.browser import chromium, need_browser, open_page  # noqa: E402


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    assert main(["validate", "--quick", "--out", str(out)]) == 0
    return out


def test_quick_campaign_records_every_stage(campaign):
    record = json.loads((campaign / "campaign.json").read_text())
    config = load_campaign(quick=True)
    assert [s["name"] for s in record["stages"]] == config["campaign"]["stages"]
    for stage in record["stages"]:
        assert stage["status"] == "done" and stage["wall_s"] >= 0, stage
    assert record["machine"]["cores"] >= 1 and record["source"]["version"]
    # the producers' own outputs, where the campaign put them
    summary = json.loads((campaign / "crosscheck" / "summary.json").read_text())
    assert summary["schema"] == SCHEMA and set(summary["codes"]) == {"native", "yade",
                                                                      "liggghts"}
    assert (campaign / "sweep" / "native" / "sweep_claims.csv").is_file()
    windows = sorted(campaign.glob("sweep/native/runs/native/*/seed1/window-*s/transport.json"))
    assert len(windows) == 2 * len(config["sweep"][0]["windows"])


def test_every_section_holds_data(campaign):
    """Every producer exists: no section of the quick campaign's page says an input is
    missing, each shows tables or figures, the dashboard and the transport section show
    the campaign's own tables (bedload.campaign.check), and the cross-check's runs are
    its own."""
    check(campaign)
    html = (campaign / "report.html").read_text()
    sections, _ = sections_of(html)
    assert "inputs missing" not in html
    assert "{{" not in html and "{%" not in html
    text = {k: " ".join(s["text"].split()) for k, s in sections.items()}
    # cross-code: the three suites of the quick cross-check, their figures, a row whose
    # bound was added (the engines' shear spring), and the mutation table
    for suite in ("Suite 1: Impacts", "Suite 3: Contact forces", "Suite 5: Stiffness"):
        assert suite in text["crosscode"], suite
    assert sections["crosscode"]["images"] >= 3 and "tangential_spring" in text["crosscode"]
    assert "width-short the periodic width one grain short yade forcing killed" in \
        text["crosscode"]
    assert "mutants: every wrong engine input fails a test" in text["dashboard"]
    # stability: the map of every code and the campaign's extreme cases, judged
    assert "The map (crosscheck suite 5)" in text["stability"]
    assert "check's verdict against the runs: the map" in text["dashboard"]
    assert "The stability boundary located (crosscheck suite 5)" in text["stability"]
    assert "observed / predicted critical step" in text["dashboard"]
    assert re.search(r"the paper's dt = 2e-5 s native \S+ 2e-05 \S+ \S+ unstable blew-up agree",
                     text["stability"])
    # work-precision and claims: the sweep's windows and its trend claims
    assert "window-0.025s" in text["work-precision"] and "slope: error of q*" in \
        text["work-precision"]
    assert "fig2_moving_layer_trend" in text["claims"] and "sweep/native" in text["claims"]
    # what was run: the cross-check's runs counted by suite and code, not listed as runs
    assert "Runs of the cross-check" in text["runs"] and "crosscheck/runs" not in text["runs"]


def test_sections_are_numbered_in_the_order_of_the_one_list(campaign, tmp_path):
    """The page shows the sections of bedload.report.sections.ORDER in its order, each
    heading numbered by its place there; the campaign's check reads the same order, so
    a page in another order fails it."""
    html = (campaign / "report.html").read_text()
    sections, _ = sections_of(html)
    assert [(anchor, s["heading"]) for anchor, s in sections.items()] == \
        [(m.ANCHOR, f"{i}. {m.TITLE}") for i, m in enumerate(ORDER, 1)]
    first, second = (re.search(f'<section id="{a}">.*?</section>', html, re.S)
                     for a in ANCHORS[:2])
    swapped = tmp_path / "swapped"
    swapped.mkdir()
    (swapped / "report.html").write_text(html[:first.start()] + second.group()
                                         + html[first.end():second.start()] + first.group()
                                         + html[second.end():])
    with pytest.raises(AssertionError):
        check(swapped)


def test_docs_list_the_sections_in_the_order_of_the_one_list():
    """docs/report.md's table of the sections: one row per section of ORDER, numbered and
    titled as the page shows it."""
    text = (Path(__file__).parents[2] / "docs" / "report.md").read_text()
    rows = re.findall(r"^\| (\d+) \| ([^|]+) \|", text, re.M)
    assert [(int(n), title.strip()) for n, title in rows] == \
        [(i, m.TITLE) for i, m in enumerate(ORDER, 1)]


def _png(path):
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(path, dpi=50)
    plt.close(fig)


def _analysis(out, run_dir, q_star, err, crossings, crossings_err, verdict, t_from=0.01):
    """Analysis outputs in out/, in the columns `bedload analyze` writes, naming their run
    by transport.json's `run`."""
    out.mkdir(parents=True)
    y = np.arange(-8.0, 12.0, 0.5)
    (out / "transport.json").write_text(json.dumps(dict(
        q_star=q_star, q_star_err=err, q_star_crossings=crossings,
        q_star_crossings_err=crossings_err, t_from=t_from, t_to=0.05, block_s=0.01,
        run=str(run_dir))))
    profiles = {"y_over_d": y}
    for column in ("p_suspension", "p_transition", "p_saltation", "p_sheetflow",
                   "number_density", "solid_fraction", "up_over_ustar", "U_over_ustar",
                   "fdx_mean", "fdy_mean", "fdx_std", "fdy_std"):
        profiles[column] = np.exp(-np.abs(y) / 4.0)
        profiles[f"{column}_err"] = 0.05 * profiles[column]
    pd.DataFrame(profiles).to_csv(out / "profiles.csv", index=False)
    pd.DataFrame({"y_over_d": y, "collision_frequency": 10 * np.exp(-np.abs(y + 3)),
                  "collision_frequency_err": 0.5, "free_path_over_d": np.exp(y / 5),
                  "free_path_over_d_err": 0.1}).to_csv(out / "collisions.csv", index=False)
    pd.DataFrame({"mode": ["saltation", "saltation", "suspension"],
                  "definition": ["whole", "pure", "whole"],
                  "thickness_over_d": [6.0, 4.0, 2.0],
                  "thickness_over_d_err": [0.5, 0.4, 0.3]}).to_csv(out / "modes.csv",
                                                                   index=False)
    _claims(verdict).to_csv(out / "claims.csv", index=False)


def _claims(verdict, **more):
    return pd.DataFrame({"id": ["fig11_peak"], "quantity": ["collision_peak_y"],
                         "case": ["1.50"], "comparison": ["approx"], "tolerance": [1.0],
                         "paper_value": [-3.0], "measured": [-2.75], "measured_err": [0.25],
                         "margin": [3.0], "verdict": [verdict], "cases_measured": ["1.5"],
                         "note": [""], "reading": ["y/d = -3 within 1 d"],
                         "sentence": ["frequency of the collision has a peak at y/d = -3.0"],
                         "holds": [verdict == "holds"], **more})


def _record(suite, test, quantity, code, error, tolerance, status, law="own", rows=()):
    return dict(suite=suite, test=test, case="c0", quantity=quantity, code=code, law=law,
                value=0.5, reference=0.5 if tolerance is not None else None,
                reference_kind="exact", unit="", error=error, error_kind="relative",
                tolerance=tolerance, tolerance_name=f"{suite}.{quantity}", status=status,
                explained_by=list(rows), rows_detail=[], dt=1e-6, dt_error=None,
                scene_hash="0", note="")


def sensitivity_run(campaign, variant):
    """The quick campaign's one run of a sensitivity variant (its sweep's seed 1)."""
    return campaign / "sensitivity" / variant / "runs" / "native" / "paper_tau1.50" / "seed1"


def _cell(case, code, kn, fraction, predicted, observed, agreement):
    dt_crit = 1e-5
    dt = (fraction or 2.0) * dt_crit
    return dict(suite="stiffness", case=case, code=code, kn=kn, dt=dt, dt_crit=dt_crit,
                dt_over_crit=dt / dt_crit, limiting_mode="bed", fraction=fraction,
                predicted=predicted, observed=observed, reason="", agreement=agreement,
                status="fail" if agreement == "unsafe" else "pass", wall_s=0.1)


def _crosscheck(cc, campaign):
    """A cross-check's output in the layout and schema `bedload crosscheck` writes, with a
    run directory of its own under runs/ (which the report must not list as a run)."""
    (cc / "impacts").mkdir(parents=True)
    _png(cc / "impacts" / "force_history.png")
    pd.DataFrame({"impact": [1, 2], "e": [0.97, 0.98]}).to_csv(cc / "impacts" / "impacts.csv",
                                                               index=False)
    shutil.copytree(sensitivity_run(campaign, "paper"), cc / "runs" / "impacts" / "x" / "yade",
                    ignore=shutil.ignore_patterns("analysis"))
    records = [_record("impacts", "normal", "restitution", "native", 1e-4, 2e-4, "pass"),
               _record("impacts", "normal", "restitution", "yade", 3e-4, 2e-4, "fail"),
               _record("impacts", "restitution", "restitution", "liggghts", 0.02, 0.025,
                       "pass", law="scene", rows=["no_tension"]),
               _record("packing", "bed", "solid fraction", "yade", None, None, "info",
                       law="scene")]
    cells = [_cell("kn1e+06-dt0.5crit", "native", 1e6, 0.5, "stable", "stable", "agree"),
             _cell("kn1e+06-dt2crit", "native", 1e6, 2.0, "unstable", "blew-up", "agree"),
             _cell("kn1e+06-dt1.1crit", "yade", 1e6, 1.1, "unstable", "stable", "conservative"),
             _cell("paper-dt-2e-5", "native", 9.45e6, None, "unstable", "blew-up", "agree")]
    suites = dict(
        impacts=dict(number=1, title="Impacts", wall_s=1.0, cells=0, passed=False,
                     codes=["native", "yade", "liggghts"],
                     counts={"pass": 2, "fail": 1, "info": 0},
                     files=["impacts/impacts.csv", "impacts/force_history.png"]),
        packing=dict(number=2, title="Packing", wall_s=2.0, cells=0, passed=True,
                     codes=["yade"], counts={"pass": 0, "fail": 0, "info": 1}, files=[]),
        stiffness=dict(number=5, title="Stiffness", wall_s=3.0, cells=4, passed=True,
                       codes=["native", "yade"], counts={"pass": 0, "fail": 0, "info": 0},
                       files=[]))
    runs = [dict(suite="impacts", scene="x", code="yade", scene_hash="0", dt=1e-6,
                 n_particles=74, status="finished", error="", wall_s=4.5,
                 engine_version="yade 2023.02a", run_dir="runs/impacts/x/yade")]
    (cc / "summary.json").write_text(json.dumps(dict(
        schema=SCHEMA, bedload_version="0", created="2026-01-01T00:00:00+00:00",
        machine={}, quick=True, codes=["native", "yade", "liggghts"],
        engine_versions={"yade": "yade 2023.02a"}, tolerances="t.toml", wall_s=12.5,
        passed=False, counts={"pass": 2, "fail": 1, "info": 1}, suites=suites,
        records=records, cells=cells, runs=runs, tolerance_reasons={},
        gaps=[dict(suite="packing", test="bed", what="energy history",
                   why="chaotic after the first collisions")])))


def test_report_reads_the_contract_of_analysis_sweep_crosscheck_and_bench(campaign, tmp_path):
    """Constructed outputs of `bedload analyze`, `sweep`, `crosscheck` and `bench --json`
    in the layout and schema docs/report.md fixes: the page shows their values where it
    should."""
    # the campaign's runs without the analyses the campaign wrote into them: the
    # constructed analyses below stand in for them
    runs = tmp_path / "runs"
    for name in ("paper", "flow-origin-offset-+0.5-d"):
        shutil.copytree(sensitivity_run(campaign, name), runs / name,
                        ignore=shutil.ignore_patterns("analysis"))
    base, variant = runs / "paper", runs / "flow-origin-offset-+0.5-d"
    _analysis(tmp_path / "a-base", base, 12.3456, 0.42, 12.9, 0.5, "holds")
    # a shorter window of the same run: the longer one stays the run's analysis
    _analysis(tmp_path / "a-base-window", base, 11.0, 0.6, 11.0, 0.6, "undecided", t_from=0.03)
    _analysis(tmp_path / "a-variant", variant, 15.0, 0.5, 30.0, 0.5, "does not hold")
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "sweep.json").write_text(json.dumps(dict(
        cases=["paper_tau1.50"], seeds=1, engines=["native"], duration=0.05, packing=None,
        settings={}, t_from=None, runs={"native/paper_tau1.50/seed1": dict(
            status="finished", error="")}, wall_time_s=3.0)))
    pd.concat([_claims("not measured", engine="native"),
               _claims("holds", engine="native").assign(
                   id="fig2_moving_layer_trend", case="0.05..3.00", comparison="increasing",
                   cases_measured="0.5 1.5")]).to_csv(sweep / "sweep_claims.csv", index=False)
    cc = tmp_path / "crosscheck"
    _crosscheck(cc, campaign)
    (tmp_path / "demo").mkdir()  # a summary.json of someone else's: not a cross-check's
    (tmp_path / "demo" / "summary.json").write_text(json.dumps(dict(q_star=1.0)))
    bench = tmp_path / "speed.json"
    bench.write_text(json.dumps([dict(case="paper", code=c, n=74, steps=1000, wall_s=w,
                                      ns_per_particle_step=ns, state_bytes_per_particle=300.0,
                                      peak_rss_mb=100.0, threads=1)
                                 for c, w, ns in (("native", 0.01, 50.0),
                                                  ("liggghts", 0.3, 4000.0))]))
    page = build_report([runs, tmp_path / "a-base", tmp_path / "a-base-window",
                         tmp_path / "a-variant", sweep, cc, tmp_path / "demo", bench],
                        tmp_path / "report.html")
    html = page.read_text()
    assert "Inputs that break the contract" not in html
    sections, _ = sections_of(html)
    text = {k: " ".join(s["text"].split()) for k, s in sections.items()}
    # transport: q* of both methods, their agreement, the variant's change, the formulas
    assert "12.35 ± 0.42" in text["transport"] and "agree (z = 0.85)" in text["transport"]
    assert "fluid.origin_offset = 0.5" in text["transport"]
    assert "2.65 ± 0.65" in text["transport"]  # 15.0 - 12.3456 with the combined error
    assert "differ (z = 21.21)" in text["dashboard"]  # the variant's two methods
    assert "Meyer-Peter & Mueller excess 8 0.047 1.5" in text["transport"]
    # statistical errors: the run's analysis and its window, and the slope between them
    assert "a-base-window" in text["work-precision"]
    assert f"{np.log(0.6 / 0.42) / np.log(0.02 / 0.04):.3g}" in text["work-precision"]
    # claims: the sweep's (a trend among them) and each run's, by verdict
    assert "fig2_moving_layer_trend" in text["claims"] and "-2.75 ± 0.25" in text["claims"]
    for verdict in ("holds", "does not hold", "not measured"):
        assert f" {verdict} " in text["claims"], verdict
    assert "1 holds, 0 does not hold, 0 undecided, 1 not measured" in text["claims"]
    assert "1 holds, 1 does not hold, 0 undecided, 0 not measured" in text["claims"]
    # the paper's figures: Figs. 4-7 and 9-11 drawn, none reported missing
    figs = sections["paper-figures"]
    assert not figs["missing"] and figs["images"] >= 2 + 8 + 1
    # cross-check: the suites, each code's worst error over tolerance, a row whose bound
    # was added, the value without a tolerance, the figure, folded CSV, gaps
    assert "1 impacts Impacts native, yade, liggghts 2 1 0 0 1 failed" in text["crosscode"]
    assert "normal restitution own 2 0.5 1.5 (fail)" in text["crosscode"]
    assert "restitution restitution scene 1 0.8 no_tension" in text["crosscode"]
    assert "0.5 (info)" in text["crosscode"]
    assert sections["crosscode"]["images"] == 1 and "Table impacts/impacts.csv" in \
        text["crosscode"]
    assert "energy history chaotic after the first collisions" in text["crosscode"]
    assert "impacts: normal, restitution exact impacts.restitution 0.5 of tol. " \
        "1.5 of tol.; 1 fail fail" in text["dashboard"]
    assert "impacts: restitution, restitution exact impacts.restitution 0.8 of tol. " \
        "(bounds: no_tension) pass" in text["dashboard"]
    assert "packing: bed, solid fraction" not in text["dashboard"]  # info only
    # the stiffness map and the paper's case against the check
    assert sections["stability"]["images"] == 1
    assert "the map what the forced runs do no unsafe step 2 agree 1 conservative " \
        "pass" in text["dashboard"]
    assert "paper-dt-2e-5 native 9.45e+06" in text["stability"]
    # what was run: the sweep and the cross-check's run, which is not a run of the report
    assert "paper_tau1.50 1 native 0.05 the scene's 1 finished 3" in text["runs"]
    assert "impacts yade 1 1 finished 4.5" in text["runs"]
    assert "runs/impacts/x/yade" not in text["runs"]
    # the bench file given by name: both codes and the ratio to native
    assert "paper 74 liggghts 1 1000 0.3 4000 80 100" in text["performance"]


def test_a_crosscheck_of_another_schema_is_named(tmp_path):
    (tmp_path / "xc").mkdir()
    (tmp_path / "xc" / "summary.json").write_text(json.dumps(dict(schema="bedload-crosscheck/0")))
    (tmp_path / "bench.json").write_text(json.dumps([dict(
        case="paper", code="native", n=74, steps=10, wall_s=0.1, ns_per_particle_step=50.0,
        state_bytes_per_particle=1.0, peak_rss_mb=1.0, threads=1)]))
    html = build_report([tmp_path], tmp_path / "r.html").read_text()
    assert f"schema bedload-crosscheck/0; this report reads {SCHEMA}" in html
    assert sections_of(html)[0]["crosscode"]["missing"]


def test_inputs_that_break_the_contract_are_named_not_fatal(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "transport.json").write_text(json.dumps(dict(q_star=1.0)))
    (tmp_path / "bench.json").write_text(json.dumps({"case": "paper"}))
    pd.DataFrame({"case": ["x"], "error": [0.1]}).to_csv(tmp_path / "work_precision.csv")
    good = tmp_path / "good" / "bench.json"
    good.parent.mkdir()
    good.write_text(json.dumps([dict(case="paper", code="native", n=74, steps=10, wall_s=0.1,
                                     ns_per_particle_step=50.0, state_bytes_per_particle=1.0,
                                     peak_rss_mb=1.0, threads=1)]))
    html = build_report([tmp_path], tmp_path / "r.html").read_text()
    problems = html[html.index("Inputs that break the contract"):html.index("<main>")]
    assert "transport.json: lacks q_star_err" in problems
    assert "not the output of `bedload bench --json`" in problems
    assert "work_precision.csv: lacks the columns quantity, code, dt" in problems
    assert "without their run directory" in problems
    assert sections_of(html)[0]["performance"]["tables"] == 1


def test_demo_writes_its_report(tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--duration", "0.02"]) == 0
    sections, _ = sections_of((tmp_path / "report.html").read_text())
    assert tuple(sections) == ANCHORS
    # its run and scene, the check's table of it, and Figs. 2 and 3 drawn from its frames
    assert sections["runs"]["tables"] >= 2 and sections["stability"]["tables"] >= 1
    assert sections["paper-figures"]["images"] >= 2


def test_report_is_self_contained(campaign):
    html = (campaign / "report.html").read_text()
    _, links = sections_of(html)
    assert links and all(link.startswith(("data:image/png;base64,", "#")) for link in links)
    assert "<script" not in html.lower() and "@import" not in html and "url(" not in html


def test_report_errors_are_one_line(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    campaign_file = tmp_path / "campaign.toml"
    campaign_file.write_text('[campaign]\ncodes = ["native"]\nstages = ["stabilty"]\n')
    one_sweep = tmp_path / "one_sweep.toml"  # a table, where each sweep is one of [[sweep]]
    one_sweep.write_text('[campaign]\ncodes = ["native"]\nstages = ["sweep"]\n'
                         '[sweep]\ncases = ["paper_tau1.50"]\nseeds = 1\nduration = 1.0\n')
    for args, message in [
            (("report", tmp_path / "nowhere"), "no such file or directory"),
            (("report", tmp_path / "empty", "--out", tmp_path / "r.html"), "nothing to report"),
            (("report", tmp_path, "--out", tmp_path), "is a directory"),
            (("validate", "--campaign", campaign_file, "--out", tmp_path / "c"),
             "unknown stage stabilty"),
            (("validate", "--quick", "--only", "sweeps", "--out", tmp_path / "c"),
             "--only sweeps: no such stage"),
            (("validate", "--campaign", one_sweep, "--out", tmp_path / "c"),
             "the sweeps are [[sweep]] tables")]:
        assert main([str(a) for a in args]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("bedload: error: "), lines
        assert message in lines[0], lines
    assert not (tmp_path / "r.html").exists() and not (tmp_path / "c").exists()


def test_browser_renders_the_report(campaign, tmp_path):
    need_browser()
    page = campaign / "report.html"
    with chromium() as driver:
        seen = open_page(driver, page, tmp_path / "report.png")
    sections, _ = sections_of(page.read_text())
    assert seen["title"] == "bedload validation report"
    assert tuple(seen["sections"]) == ANCHORS
    expected = sum(s["images"] for s in sections.values())
    assert expected > 0 and len(seen["images"]) == expected
    broken = [i for i in seen["images"] if not i["complete"] or i["width"] <= 0]
    assert not broken, broken
    errors = [entry for entry in seen["log"] if entry["level"] == "SEVERE"]
    assert not errors, errors
    shot = (tmp_path / "report.png").read_bytes()
    assert shot[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(shot[16:20], "big"), int.from_bytes(shot[20:24], "big")
    assert width >= 800 and height >= seen["height"] * 0.9  # the whole page, not a window
    print(f"\n[browser] {len(seen['images'])} images, {width} x {height} px page, "
          f"screenshot {tmp_path / 'report.png'}")


def test_summary_holds_the_campaign_tables_without_this_machine_paths(campaign, tmp_path,
                                                                     monkeypatch):
    """`python -m bedload.campaign.summary` (validation/README.md): the campaign's small
    tables, with its paths written as given."""
    from bedload.campaign.summary import main as summary_main
    dest = tmp_path / "summary"
    (dest / "stale").mkdir(parents=True)  # of an earlier campaign: it goes
    monkeypatch.chdir(campaign.parent)
    assert summary_main([campaign.name, str(dest)]) == 0
    names = {str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file()}
    assert {"campaign.json", "extremes.csv", "bench.json", "crosscheck/cells.csv",
            "crosscheck/records.csv", "crosscheck/suites.json", "sensitivity.csv",
            "sweep-native/transport.csv", "sweep-native/sweep_claims.csv"} <= names
    assert {n for n in names if n.startswith("work_precision/")} == {
        f"work_precision/{p.parent.name}.csv"
        for p in campaign.glob("work_precision/*/work_precision.csv")}
    for name in names:
        text = (dest / name).read_text()
        assert str(campaign) not in text and "/tmp" not in text, name
    suites = json.loads((dest / "crosscheck" / "suites.json").read_text())
    assert "records" not in suites and suites["passed"] is True
    records = pd.read_csv(dest / "crosscheck" / "records.csv")
    assert len(records) == sum(sum(s["counts"].values()) for s in suites["suites"].values())
    sensitivity = pd.read_csv(dest / "sensitivity.csv")
    assert set(sensitivity["variant"]) == {"paper", "flow-origin-offset-+0.5-d"}
    assert sensitivity["q_star"].notna().all()
    paper = sensitivity[sensitivity["variant"] == "paper"]
    assert (paper["change"] == 0).all() and sensitivity["change_err"].notna().all()
    assert summary_main([str(tmp_path / "nothing"), str(dest)]) == 1


def test_the_check_lets_a_named_stage_not_run_say_so_and_nothing_else(campaign, tmp_path):
    """A block that says how to run a named stage the campaign did not run (its
    campaign.json lacks it) is what the report should show; the same block for a stage
    that ran, or a block of another command, fails the check."""
    html = (campaign / "report.html").read_text()
    block = ('<div class="missing"><p>Missing: q* against the width.</p><p>Produced by: '
             '<code>bedload validate --only convergence</code></p></div>')
    at = html.index('<section id="transport">')
    at = html.index("</h2>", at) + len("</h2>")
    record = json.loads((campaign / "campaign.json").read_text())
    for stages, command, passes in (
            ([s for s in record["stages"] if s["name"] != "convergence"],
             "bedload validate --only convergence", True),
            (record["stages"], "bedload validate --only convergence", False),
            ([s for s in record["stages"] if s["name"] != "convergence"],
             "bedload sweep --out DIR", False)):
        case = tmp_path / f"case-{len(stages)}-{passes}-{command.split()[1]}"
        case.mkdir()
        (case / "report.html").write_text(
            html[:at] + block.replace("bedload validate --only convergence", command)
            + html[at:])
        (case / "campaign.json").write_text(json.dumps(dict(record, stages=stages)))
        for table in [*campaign.glob("work_precision/*/*.csv"),
                      *campaign.glob("sweep/*/transport.csv"),
                      campaign / "crosscheck" / "summary.json"]:  # what check reads
            (case / table.relative_to(campaign)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(table, case / table.relative_to(campaign))
        if passes:
            check(case)
        else:
            with pytest.raises(AssertionError):
                check(case)
