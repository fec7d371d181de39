"""The transport section's convergence block from the convergence stage's table
(synthetic here): each setting with its error against the target, the recommended
domain, the depth's verdict; a missing block where the stage has not run."""

from __future__ import annotations

import pandas as pd

from bedload.report import convergence
from bedload.report.inputs import CONVERGENCE_COLUMNS, Inputs


def _table():
    rows = []
    for columns, q in ((5, 20.0), (10, 23.9), (20, 24.0), (40, 24.1)):
        rows.append(dict(study="width", case="paper_tau1.50", shields=1.5, columns=columns,
                         layers=14, seeds=4, q_star=q, q_star_err=0.2, rel_err=0.2 / q,
                         err_ok=True, non_stationary_seeds="", u_bottom_over_ustar=0.0,
                         u_bottom_over_ustar_err=0.0))
    for layers, q in ((14, 40.0), (28, 46.0)):
        rows.append(dict(study="depth", case="paper_tau3.00", shields=3.0, columns=5,
                         layers=layers, seeds=4, q_star=q, q_star_err=1.6, rel_err=0.04,
                         err_ok=False, non_stationary_seeds="2", u_bottom_over_ustar=0.3,
                         u_bottom_over_ustar_err=0.05))
    return pd.DataFrame(rows)[list(CONVERGENCE_COLUMNS)]


def test_the_block_shows_each_setting_the_recommended_domain_and_the_depth_verdict():
    blocks = convergence.blocks(Inputs(roots=[], convergence=_table()))
    kinds = [b.kind for b in blocks]
    assert kinds == ["figure", "table", "table", "text", "table"]
    settings, width, text, depth = blocks[1], blocks[2], blocks[3], blocks[4]
    assert len(settings.rows) == 6
    assert settings.rows[4][6].css == "fail"  # 4 % against the 3 % target
    assert settings.rows[4][8] == "seeds 2 drift"
    assert width.rows[0][3] == 10  # 5 columns is off, 10 agrees with 40
    assert text.text.startswith("Recommended domain: 10 columns")
    assert depth.rows[0][3].text == "yes"  # 6.0 against 2 x 2.26


def test_without_the_stage_the_block_says_how_to_run_it():
    (block,) = convergence.blocks(Inputs(roots=[]))
    assert block.kind == "missing" and block.command == "bedload validate --only convergence"
