"""The paper's claims: the records ship with the package and are judged on
measurements; the empirical formulas are read from their data file."""

import numpy as np
import pandas as pd
import pytest

from bedload.analysis import claims, formulas, quantities


def test_every_claim_names_a_measured_quantity_and_quotes_the_paper():
    table = claims.table()
    assert table["id"].is_unique and len(table) >= 40
    assert set(table["quantity"]) <= set(quantities.QUANTITIES)
    assert set(table["comparison"]) <= {"approx", "greater", "less", "increasing", "decreasing"}
    assert table["sentence"].str.len().min() > 40


def measured(quantity, values, errors):
    cases = [0.05, 0.25, 0.5, 1.5, 3.0][:len(values)]
    return pd.DataFrame(dict(quantity=quantity, case=cases, value=values, err=errors))


def claim(**row):
    base = dict(id="x", quantity="q", case="0.05..3.00", comparison="greater", value=0.0,
                tolerance=0.0, reading="", sentence="")
    return pd.DataFrame([dict(base, **row)], dtype=object).astype({"value": float,
                                                                    "tolerance": float})


@pytest.mark.parametrize("comparison, case, value, tolerance, values, errors, verdict", [
    ("approx", "1.50", -3.0, 1.0, [0, 0, 0, -3.2], [1, 1, 1, 0.2], "holds"),
    ("approx", "1.50", -3.0, 1.0, [0, 0, 0, -5.0], [1, 1, 1, 0.2], "does not hold"),
    ("approx", "1.50", -3.0, 1.0, [0, 0, 0, -4.2], [1, 1, 1, 0.2], "undecided"),
    ("greater", "0.05..0.25", 1.0, 0.0, [3.0, 0.5], [0.1, 0.1], "does not hold"),
    ("less", "0.05..3.00", 0.1, 0.0, [0.01, 0.02, 0.03], [0.001, 0.001, np.nan], "holds"),
    ("increasing", "0.05..3.00", 0.0, 0.0, [1.0, 2.0, 3.0], [0.1, 0.1, 0.1], "holds"),
    ("increasing", "0.05..3.00", 0.0, 0.0, [1.0, 3.0, 2.0], [0.1, 0.1, 0.1], "does not hold"),
    ("decreasing", "0.05..3.00", 0.0, 0.0, [3.0, 2.0], [0.1, 0.1], "holds"),
    ("greater", "0.05..3.00", 0.0, 0.0, [1.0, np.nan], [0.1, 0.1], "not measured"),
])
def test_verdicts(comparison, case, value, tolerance, values, errors, verdict):
    row = claims.evaluate(measured("q", values, errors),
                          claim(comparison=comparison, case=case, value=value,
                                tolerance=tolerance)).iloc[0]
    assert row["verdict"] == verdict


def test_a_trend_needs_two_cases_and_a_case_outside_the_range_is_left_out():
    one = measured("q", [1.0], [0.1])
    assert claims.evaluate(one, claim(comparison="increasing")).empty
    assert claims.evaluate(one, claim(case="1.50")).empty
    assert claims.evaluate(one, claim()).iloc[0]["holds"]


def test_formulas_from_the_data_file():
    q = formulas.evaluate([0.04, 1.0]).iloc
    assert q[1]["mpm"] == pytest.approx(8 * 0.953**1.5)
    assert q[1]["wong_parker_16"] == pytest.approx(4.93 * 0.953**1.6)
    assert q[1]["nielsen"] == pytest.approx(12 * 0.95)
    assert q[1]["wilson"] == pytest.approx(12.0)
    assert q[1]["ashida_michiue"] == pytest.approx(17 * 0.95 * (1 - np.sqrt(0.05)))
    assert q[0]["mpm"] == 0.0 and q[0]["ashida_michiue"] == 0.0 and q[0]["wilson"] > 0
    assert formulas.table()["source"].str.contains(r"\(19\d\d|\(20\d\d").all()
