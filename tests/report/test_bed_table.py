"""The report shows the packed bed of each analysed run (bed.json, written by
`bedload analyze`) in section 1, beside the runs: built from a constructed run of a
hexagonal bed at rest, whose measures are known (a crystal: mean |psi_6| 1, every grain
crystalline, a flat surface)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import bedload
from bedload.analysis import analyze, write
from bedload.campaign.check import sections_of
from bedload.constants import HEX_LAYER
from bedload.report.build import build_report
from bedload.report.cases import variant_of
from support.synthetic import COLUMNS, D, scene, times, tracks, write_result

ROWS = 4


def test_the_report_shows_the_packed_bed(tmp_path):
    t = times(0.2)
    r = np.repeat(np.arange(1, ROWS + 1), COLUMNS)
    k = np.tile(np.arange(COLUMNS), ROWS)
    x = ((k + 0.5 + 0.5 * (r % 2)) * D)[:, None] + 0 * t
    y = ((r - ROWS) * HEX_LAYER * D)[:, None] + 0 * t  # the top row on the flow origin
    run = write_result(tmp_path / "run", scene(), t,
                       tracks(x.shape[0], t.size, x_unwrapped=x, y=y, ncontact=6),
                       fixed_y=-ROWS * HEX_LAYER * D).dir
    write(analyze(bedload.open_result(run), t_from=0.05), run / "analysis",
          figures=False)
    record = json.loads((run / "analysis" / "bed.json").read_text())
    assert record["psi6_mean"] == pytest.approx(1.0) and record["roughness_d"] == 0.0
    html = build_report([run], tmp_path / "r.html").read_text()
    assert "Inputs that break the contract" not in html
    text = " ".join(sections_of(html)[0]["runs"]["text"].split())
    assert "Packed beds at t = 0 (bed.json)" in text
    # no energy stream: no time at rest; a flat surface: exposures without spread
    bulk, phi = f"{record['solid_fraction_bulk']:.3g}", f"{record['exposure_mean']:.4g}"
    assert f"/run lattice 0.3 - {ROWS * COLUMNS} 1 1 6 {bulk} 0 {phi} " in text


def test_a_deposition_is_a_variant_of_the_paper_case():
    """The report groups a deposition apart from the paper's lattice bed (its packing
    time is a setting, not a variant)."""
    rained = scene(**{"bed.preparation": "deposition", "time.packing": 1.0})
    assert variant_of(rained) == "bed.preparation = deposition"
    assert variant_of(scene()) == ""
