"""The model-form band of q* (bedload.analysis.sensitivity) from a constructed
sensitivity table in the columns of sensitivity.csv: the range of q* over the paper's
case and its variants, a case without a variant has none; and two mutants the test must
catch (so that it can fail): the band of the paper's row alone, and the paper's q* with
its statistical error taken for the band."""

import pandas as pd
import pytest

from bedload.analysis import sensitivity
from bedload.analysis.sensitivity import BASE
from support.bands import MUTANTS

# (variant, shields, q_star, q_star_err): at tau* = 1.5 the paper's case lies inside the
# band, at 3.0 it is its top; the errors are wider than the spread of the variants
ROWS = [(BASE, 1.5, 24.0, 3.0), ("spring-caps-off", 1.5, 25.4, 0.4),
        ("sphere-inertia", 1.5, 22.5, 0.5), ("width-10-d", 1.5, 23.1, 2.0),
        (BASE, 3.0, 45.4, 4.0), ("spring-caps-off", 3.0, 44.6, 0.7),
        (BASE, 0.5, 7.5, 0.2)]  # tau* = 0.5: the paper's sweep alone, no variant


def table() -> pd.DataFrame:
    return pd.DataFrame([dict(variant=v, engine="native", case=f"paper_tau{t:.2f}",
                              shields=t, seeds=3, q_star=q, q_star_err=e)
                         for v, t, q, e in ROWS])


def check_band():
    found = sensitivity.model_form_band(table()).set_index("shields")
    assert list(found.index) == [1.5, 3.0]  # 0.5 has no variant: no band
    assert found.loc[1.5, ["q_min", "q_max", "variants"]].tolist() == [22.5, 25.4, 3]
    assert found.loc[1.5, ["lowest", "highest"]].tolist() == ["sphere-inertia",
                                                             "spring-caps-off"]
    assert found.loc[3.0, ["q_min", "q_max", "variants"]].tolist() == [44.6, 45.4, 1]
    assert found.loc[3.0, "highest"] == BASE


def test_the_band_is_the_range_of_q_over_the_paper_case_and_its_variants():
    check_band()


def test_a_case_without_its_paper_row_or_a_variant_has_no_band():
    rows = table()
    assert sensitivity.model_form_band(rows[rows["variant"] != BASE]).empty
    assert sensitivity.model_form_band(rows[rows["shields"] == 0.5]).empty
    failed = rows.assign(q_star=rows["q_star"].where(rows["variant"] != "sphere-inertia"))
    band = sensitivity.model_form_band(failed).set_index("shields")  # a variant's q* lost
    assert band.loc[1.5, ["q_min", "variants"]].tolist() == [23.1, 2]


@pytest.mark.parametrize("mutant", MUTANTS)
def test_the_band_test_catches_a_band_not_taken_over_the_variants(monkeypatch, mutant):
    monkeypatch.setattr(sensitivity, "model_form_band", mutant)
    with pytest.raises(AssertionError):
        check_band()


def test_two_way_coupling_stands_outside_the_band_of_the_paper_s_model():
    """The two-way variant (as sensitivity.csv and as the report name it) moves q* far
    above the band: the band stays that of the one-way variants. Mutant: taken over every
    variant, its top would be the two-way's."""
    import tomllib
    from bedload.campaign.stages import CAMPAIGN_FILE, _slug

    variants = tomllib.loads(CAMPAIGN_FILE.read_text())["sensitivity"]["variant"]
    coupled = [_slug(v["name"]) for v in variants
               if v["set"].get("fluid.coupling") == "two-way"]
    assert coupled and all(name in sensitivity.OTHER_MODEL for name in coupled)
    for name in coupled + ["fluid.coupling = two-way"]:
        rows = pd.concat([table(), pd.DataFrame([dict(
            variant=name, engine="native", case="paper_tau1.50", shields=1.5, seeds=3,
            q_star=40.0, q_star_err=1.0)])], ignore_index=True)
        band = sensitivity.model_form_band(rows).set_index("shields")
        assert band.loc[1.5, ["q_max", "variants"]].tolist() == [25.4, 3]


def test_an_empty_table_has_no_band():
    """No analysed run with a variant (a campaign without the sensitivity stage)."""
    empty = table().iloc[0:0]
    assert sensitivity.model_form_band(empty).empty
    assert list(sensitivity.model_form_band(empty).columns) == list(sensitivity.BAND_COLUMNS)
