"""The model-form band of q* beside q* in every table of the report that shows it (the
transport rate, the model-form band itself, the statistical errors, the dt study), from
constructed analysed runs of the paper's case and two variants at tau* = 1.5 (the
sensitivity stage's sweeps) and of the paper's case alone at 0.5, and two sweeps of a dt
study: the band is the range of q* over the paper's case and its variants, 'not run'
where no variant was; and two mutants of the band (bedload.report.sensitivity's) that the
test must catch."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from bedload import Scene
from bedload.analysis.sensitivity import BASE
from bedload.report import sensitivity
from bedload.report.inputs import collect
from bedload.report.sections import transport, work_precision
from support.bands import MUTANTS
from support.synthetic import analysed_run

# (folder, tau*, the keys of its variant, seed, q*, its error); the paper's case at 1.5 is
# the seeds' mean 10.2, inside the band of its variants, 9 .. 12
RUNS = [("paper-1", 1.5, {}, 1, 10.0, 0.5), ("paper-2", 1.5, {}, 2, 10.4, 0.5),
        ("offset", 1.5, {"fluid.origin_offset": 0.5}, 1, 12.0, 0.5),
        ("sphere", 1.5, {"particles.inertia": "sphere"}, 1, 9.0, 0.4),
        ("paper-tau0.5", 0.5, {}, 1, 3.0, 0.2)]
BAND = "9 .. 12 (2 variants)"


def inputs(root):
    for name, tau, keys, seed, q, err in RUNS:
        analysed_run(root / "runs" / name, Scene().replace(**{
            "fluid.shields": tau, "run.seed": seed, **keys}), q, err)
    for dt in (1e-6, 2e-6):  # the dt study: two sweeps of the paper's case at 1.5
        sweep = root / f"dt-{dt:g}"
        sweep.mkdir()
        (sweep / "sweep.json").write_text(json.dumps(dict(
            cases=["paper_tau1.50"], seeds=5, engines=["synthetic"],
            settings={"time.dt": dt}, runs={})))
        pd.DataFrame([dict(engine="synthetic", case="paper_tau1.50", shields=1.5, seeds=5,
                           q_star=24.0, q_star_err=0.3)]).to_csv(sweep / "transport.csv",
                                                                 index=False)
    return collect([root])


def rows(section, column) -> list:
    """Every row, as {column: text}, of the section's tables that have `column`."""
    return [dict(zip(b.columns, (getattr(c, "text", c) for c in row)))
            for b in section.blocks if b.kind == "table" and column in b.columns
            for row in b.rows]


def check_bands(found):
    rate = {r["tau*"]: r["model-form band"] for r in rows(transport.build(found), "seeds")}
    assert rate == {"1.5": BAND, "0.5": "not run"}
    (band,) = rows(transport.build(found), "model-form band of q*")
    assert band == {"tau*": "1.5", "code": "synthetic", "model-form band of q*": BAND,
                    "its width": "3", "lowest q* from": "particles.inertia = sphere",
                    "highest q* from": "fluid.origin_offset = 0.5"}
    timed = rows(work_precision.build(found), "model-form band")
    statistical = {r["analysis"].split("/")[-2]: r["model-form band"] for r in timed
                   if "analysis" in r}
    assert statistical == {"paper-1": BAND, "paper-2": BAND, "offset": "-", "sphere": "-",
                           "paper-tau0.5": "not run"}  # a variant's q* has no band of its own
    assert [r["model-form band"] for r in timed if "dt (s)" in r] == [BAND, BAND]


def test_every_table_of_q_shows_its_case_s_model_form_band(tmp_path):
    check_bands(inputs(tmp_path))


def test_the_report_s_sensitivity_table_is_the_seeds_mean_of_each_variant(tmp_path):
    found = sensitivity.table(inputs(tmp_path).runs).set_index("variant")
    assert found.loc[[BASE, "fluid.origin_offset = 0.5", "particles.inertia = sphere"],
                     "q_star"].tolist() == pytest.approx([10.2, 12.0, 9.0])
    assert found["seeds"].to_dict() == {BASE: 2, "fluid.origin_offset = 0.5": 1,
                                        "particles.inertia = sphere": 1}
    assert set(found["shields"]) == {1.5}  # tau* = 0.5 has no variant


@pytest.mark.parametrize("mutant", MUTANTS)
def test_the_band_test_catches_a_band_not_taken_over_the_variants(tmp_path, monkeypatch,
                                                                   mutant):
    found = inputs(tmp_path)
    monkeypatch.setattr(sensitivity, "model_form_band", mutant)
    with pytest.raises(AssertionError):
        check_bands(found)
