"""The flow as LIGGGHTS sees it (bedload.engines.liggghts): the piecewise-linear fits of
the flow table written into the deck reproduce bedload.flow.FlowTable to their stated
tolerance. The formulas are read back from the rendered deck and evaluated here."""

from __future__ import annotations

import re

import numpy as np
import pytest

import bedload
from bedload import engines
from bedload.engines import liggghts
from bedload.flow import FlowTable, GAMMA, ROOT_1MG2, SU_PHI, SV_PHI, U_E

Y0 = 0.0312  # m, an arbitrary flow origin substituted for ${y0}
COLUMNS = {"ue": (U_E, "u"), "su": (SU_PHI, "u"), "sv": (SV_PHI, "u"),
           "gam": (GAMMA, "plain"), "root": (ROOT_1MG2, "plain")}


def deck_formulas(scene, tmp_path) -> dict:
    deck = engines.generate(scene, "liggghts", tmp_path)[0].read_text()
    return dict(re.findall(r"^variable (\w+) atom (.+)$", deck, re.M))


def evaluate(formula: str, y_flow: np.ndarray) -> np.ndarray:
    """A hinge formula of the deck at flow elevations y_flow (only numbers, y, + - * ( ) >)."""
    text = formula.replace("${y0}", repr(Y0))
    assert re.fullmatch(r"[0-9eE.+\-*()>y]+", text), text[:80]
    return eval(text, {"__builtins__": {}}, {"y": y_flow + Y0})


@pytest.mark.parametrize("exposure", ["area", "centre"])
@pytest.mark.parametrize("shields", [0.05, 0.5, 3.0])
def test_fits_reproduce_the_flow_table(exposure, shields, tmp_path):
    scene = bedload.Scene().replace(**{"fluid.exposure": exposure, "fluid.shields": shields})
    table = FlowTable(scene)
    formulas = deck_formulas(scene, tmp_path)
    rng = np.random.default_rng(3)
    # the table's grid, random points between, and points beyond both ends
    d = scene.particles.diameter
    y = np.concatenate([table.y, rng.uniform(table.y[0] - 2 * d, table.y[-1] + 2 * d, 4000)])
    expected = table.at(y)
    for name, (column, kind) in COLUMNS.items():
        atol = (liggghts.ATOL_VELOCITY * table.u_star if kind == "u"
                else liggghts.ATOL_PLAIN)
        got = evaluate(formulas[name], y)
        bound = atol + liggghts.RTOL * np.abs(expected[:, column])
        # between grid rows both are linear; allow for the interpolation of the bound
        assert np.all(np.abs(got - expected[:, column]) <= 1.5 * bound), name


def test_still_water_needs_no_terms(tmp_path):
    scene = bedload.Scene().replace(**{"fluid.shields": 0.0, "turbulence.enabled": False})
    assert deck_formulas(scene, tmp_path)["ue"] == "0"


def test_hinge_fit_is_exact_on_a_polyline():
    y = np.linspace(0.0, 1.0, 101)
    f = np.interp(y, [0.0, 0.3, 0.5, 1.0], [1.0, 2.0, -1.0, -1.0])
    fit = liggghts.fit_hinges(y, f, atol=1e-12, rtol=0.0)
    assert fit.knots <= 5 and fit.error < 1e-12
    rebuilt = fit.start + sum(c * np.maximum(0.0, y - k) for c, k in fit.terms)
    assert np.allclose(rebuilt, f, atol=1e-12)
