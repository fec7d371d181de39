"""The validation report (bedload.report): built from the short campaign (`bedload validate
--quick`), every section holds data or says which input is missing and the command that
makes it; the page reads the input contract of docs/report.md (constructed analysis and
cross-check outputs show up as given); it is self-contained; and a real headless browser
renders it, loads every image and logs no error.
"""

from __future__ import annotations

import json
import shutil

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from bedload.cli import main  # noqa: E402
from bedload.report.build import build_report  # noqa: E402
from bedload.report.campaign import load_campaign, subcommands  # noqa: E402
from bedload.report.work_precision import observed_order  # noqa: E402
from report_helpers import chromium, need_browser, open_page, sections_of  # noqa: E402

SECTIONS = ("runs", "dashboard", "stability", "work-precision", "equivalence", "crosscode",
            "paper-figures", "transport", "claims", "performance")
# the sections whose inputs the short campaign makes itself, and those made by commands
# that may not exist in this bedload (then the section must name them)
OWN = ("runs", "dashboard", "stability", "work-precision", "equivalence", "performance")
BY_COMMAND = {"crosscode": "crosscheck", "paper-figures": "analyze", "transport": "analyze",
              "claims": "analyze"}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    assert main(["validate", "--quick", "--out", str(out)]) == 0
    return out


def test_quick_campaign_records_every_stage(campaign):
    record = json.loads((campaign / "campaign.json").read_text())
    config = load_campaign(quick=True)
    assert [s["name"] for s in record["stages"]] == config["campaign"]["stages"]
    available = subcommands()
    for stage in record["stages"]:
        assert stage["wall_s"] >= 0
        if stage["name"] in ("sweep", "crosscheck") and stage["name"] not in available:
            assert stage["status"] == "missing" and stage["name"] in stage["reason"]
        elif stage["name"] in ("stability", "work-precision", "bench"):
            assert stage["status"] == "done", stage
    assert record["machine"]["cores"] >= 1 and record["source"]["version"]


def test_every_section_holds_data_or_names_what_is_missing(campaign):
    html = (campaign / "report.html").read_text()
    sections, _ = sections_of(html)
    assert tuple(sections) == SECTIONS
    available = subcommands()
    for name, s in sections.items():
        data = s["tables"] + s["images"]
        assert data or s["missing"], f"section {name} is empty"
        for m in s["missing"]:
            assert m["command"].strip(), f"section {name}: a missing input without a command"
        if name in OWN:
            assert data, f"section {name} has no data from the campaign: {s['missing']}"
        elif BY_COMMAND[name] not in available:
            commands = " ".join(m["command"] for m in s["missing"])
            assert f"bedload {BY_COMMAND[name]}" in commands or \
                (name == "transport" and "bedload sweep" in commands), (name, s["missing"])
    assert "{{" not in html and "{%" not in html


def test_dashboard_shows_the_work_precision_table(campaign):
    """Each known answer of the campaign's CSVs is a dashboard row with its error at the
    finest dt, and the errors fall with dt at first order or better in every code."""
    wp = pd.concat([pd.read_csv(p) for p in campaign.glob("work_precision/*/*.csv")])
    ok = wp[wp["status"] == "ok"]
    html = (campaign / "report.html").read_text()
    dashboard = sections_of(html)[0]["dashboard"]["text"]
    for (quantity, code), g in ok.groupby(["quantity", "code"]):
        finest = g.loc[g["dt"].idxmin()]
        assert quantity in dashboard
        assert f"{finest['error']:.2g} (dt {finest['dt']:.2g})" in dashboard, (quantity, code)
        if not quantity.startswith("fixed-row load"):  # a static balance: no order in dt
            assert observed_order(g["dt"], g["error"]) > 0.8, (quantity, code, g)
    assert set(ok["code"]) >= {"native"}


def _png(path):
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(path, dpi=50)
    plt.close(fig)


def _analysis(out, run_dir, q_star, err, crossings, crossings_err, holds):
    """Analysis outputs in out/, naming their run by transport.json's `run`."""
    out.mkdir(parents=True)
    y = np.arange(-8.0, 12.0, 0.5)
    (out / "transport.json").write_text(json.dumps(dict(
        q_star=q_star, q_star_err=err, q_star_crossings=crossings,
        q_star_crossings_err=crossings_err, t_from=0.01, t_to=0.05, block_s=0.01,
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
    pd.DataFrame({"id": ["collision-peak"], "case": ["tau* = 1.5"],
                  "quantity": ["y/d of the collision-frequency peak"], "paper_value": [-3.0],
                  "comparison": ["near"], "tolerance": [1.0], "measured": [-2.75],
                  "measured_err": [0.25], "holds": [holds],
                  "sentence": ["frequency of the collision has a peak at y/d = -3.0"]}
                 ).to_csv(out / "claims.csv", index=False)


def test_report_reads_the_contract_of_analysis_crosscheck_and_bench(campaign, tmp_path):
    """Constructed outputs of `bedload analyze`, `crosscheck` and `bench --json` in the
    layout docs/report.md fixes: the page shows their values where it should."""
    # the campaign's runs without the analyses `bedload analyze` wrote into them: the
    # constructed analyses below stand in for them
    runs = tmp_path / "runs"
    for name in ("paper", "flow-origin-offset-+0.5-d"):
        shutil.copytree(campaign / "sensitivity" / name, runs / name,
                        ignore=shutil.ignore_patterns("analysis"))
    base, variant = runs / "paper", runs / "flow-origin-offset-+0.5-d"
    _analysis(tmp_path / "a-base", base, 12.3456, 0.42, 12.9, 0.5, True)
    _analysis(tmp_path / "a-variant", variant, 15.0, 0.5, 30.0, 0.5, False)
    cc = tmp_path / "crosscheck"
    cc.mkdir()
    _png(cc / "impacts.png")
    pd.DataFrame({"pair": [1, 2], "fn_native": [0.1, 0.2], "fn_yade": [0.1, 0.21]}).to_csv(
        cc / "forces.csv", index=False)
    (cc / "summary.json").write_text(json.dumps(dict(
        engines=["native", "yade"], quick=True, wall_s=12.5,
        comparisons=[dict(suite="impacts", name="pair head-on", quantity="e_n",
                          reference=0.97839, tolerance=1e-3,
                          values=dict(native=0.97871, yade=0.97871), **{"pass": True}),
                     dict(suite="forces", name="fixed-row load", quantity="load/weight",
                          reference=1.0, tolerance=1e-5, values=dict(native=1.0, yade=1.2),
                          errors=dict(native=0.0, yade=0.2), equivalence_row="spring_caps",
                          **{"pass": False})],
        figures=[dict(file="impacts.png", caption="impact force histories")],
        tables=[dict(file="forces.csv", caption="pair forces")])))
    pd.DataFrame({"code": ["native"] * 4, "kn": [1e6, 1e6, 1e8, 1e8],
                  "dt": [1e-6, 1e-5, 1e-7, 1e-6], "dt_crit": [2e-5, 2e-5, 2e-6, 2e-7],
                  "predicted": ["stable", "stable", "stable", "unstable"],
                  "outcome": ["stable", "inaccurate", "stable", "blew up"]}).to_csv(
        cc / "stiffness_map.csv", index=False)
    bench = tmp_path / "speed.json"
    bench.write_text(json.dumps([dict(case="paper", code=c, n=74, steps=1000, wall_s=w,
                                      ns_per_particle_step=ns, state_bytes_per_particle=300.0,
                                      peak_rss_mb=100.0, threads=1)
                                 for c, w, ns in (("native", 0.01, 50.0),
                                                  ("liggghts", 0.3, 4000.0))]))
    page = build_report([runs, tmp_path / "a-base", tmp_path / "a-variant", cc, bench],
                        tmp_path / "report.html")
    sections, _ = sections_of(page.read_text())
    text = {k: " ".join(s["text"].split()) for k, s in sections.items()}
    # transport: q* of both methods, their agreement, the variant's change
    assert "12.35 ± 0.42" in text["transport"] and "agree (z = 0.85)" in text["transport"]
    assert "fluid.origin_offset = 0.5" in text["transport"]
    assert "2.65 ± 0.65" in text["transport"]  # 15.0 - 12.3456 with the combined error
    assert "differ (z = 21.21)" in text["dashboard"]  # the variant's two methods
    # claims: one row per run, its verdict and measured value
    assert "collision-peak" in text["claims"] and "-2.75 ± 0.25" in text["claims"]
    assert " holds " in text["claims"] and " does not hold " in text["claims"]
    # the paper's figures: Figs. 4-7 and 9-11 drawn, none reported missing
    figs = sections["paper-figures"]
    assert not figs["missing"] and figs["images"] >= 2 + 8 + 1
    # crosscheck: the comparisons, their verdicts, the explaining row, its figure and table
    assert "pair head-on" in text["crosscode"] and "spring_caps" in text["crosscode"]
    assert sections["crosscode"]["images"] == 1 and "pair forces" in text["crosscode"]
    assert "impacts: pair head-on (e_n)" in text["dashboard"]
    # the stiffness map and its agreement with the check
    assert sections["stability"]["images"] == 1
    assert "3 of 4 cells agree, 0 disagree" in text["dashboard"]
    # the bench file given by name: both codes and the ratio to native
    assert "paper 74 liggghts 1 1000 0.3 4000 80 100" in text["performance"]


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
    assert tuple(sections) == SECTIONS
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
    for args, message in [
            (("report", tmp_path / "nowhere"), "no such file or directory"),
            (("report", tmp_path / "empty", "--out", tmp_path / "r.html"), "nothing to report"),
            (("report", tmp_path, "--out", tmp_path), "is a directory"),
            (("validate", "--campaign", campaign_file, "--out", tmp_path / "c"),
             "unknown stage stabilty"),
            (("validate", "--quick", "--only", "sweeps", "--out", tmp_path / "c"),
             "--only sweeps: no such stage")]:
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
    assert tuple(seen["sections"]) == SECTIONS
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
