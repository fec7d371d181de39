"""The report's measured-data section from the measured stage's tables (synthetic here):
Q* of the seeds against the data's, the length study apart, and a missing block where the
stage has not run."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bedload.analysis.measured import seed_summary
from bedload.report.inputs import Inputs, MEASURED_COLUMNS, MEASURED_PROFILE_COLUMNS
from bedload.report.sections import measured


def rows(sweep, columns, q, data="frey2014_exp6", q_data=0.0664, coupling="two-way"):
    out = []
    for seed, value in enumerate(q, 1):
        out.append(dict(sweep=sweep, data=data, code="native", coupling=coupling, seed=seed,
                        columns=columns,
                        q_star_run=value, q_star_run_err=0.001, q_star_run_all=value,
                        q_star_run_all_err=0.001, q_star_data=q_data, rms_phi=0.01,
                        rms_u_p_m_per_s=0.02, channel_bottom_over_d=0.96,
                        moving_layer_run_d=1.2, moving_layer_data_d=1.31,
                        bed_surface_run_d=7.1, bed_surface_data_d=7.12))
    return out


def profiles(table):
    z = np.linspace(3.0, 8.7, 20)
    out = [pd.DataFrame(dict(sweep=r.sweep, data=r.data, code=r.code, coupling=r.coupling,
                             seed=r.seed,
                             z_over_d=z, phi_data=0.5, u_p_data_m_per_s=0.1, phi_run=0.5,
                             phi_run_err=0.01, u_p_run_m_per_s=0.1, u_p_run_err_m_per_s=0.01))
           for r in table.itertuples()]
    return pd.concat(out, ignore_index=True)[list(MEASURED_PROFILE_COLUMNS)]


def test_seed_summary_is_the_seeds_mean_with_the_spread_over_root_n():
    """Four seeds of 0.05, 0.06, 0.07, 0.08 with own errors 0.001: the spread (sd 0.0129)
    over sqrt(4) dominates. Mutant: the sd itself as the error is twice as large."""
    table = pd.DataFrame(rows("frey2014_exp6", 40, [0.05, 0.06, 0.07, 0.08]))
    s = seed_summary(table).iloc[0]
    sd = float(np.std([0.05, 0.06, 0.07, 0.08], ddof=1))
    assert s["seeds"] == 4 and s["q_star_run"] == pytest.approx(0.065)
    assert s["q_star_run_err"] == pytest.approx(sd / 2, rel=1e-12)
    assert s["q_star_run_err"] != pytest.approx(sd, rel=0.1)


def test_the_section_shows_each_run_against_its_data_and_the_length_study_apart():
    table = pd.DataFrame(rows("frey2014_exp6", 40, [0.05, 0.07])
                         + rows("frey2014_exp14", 40, [0.1, 0.12], data="frey2014_exp14")
                         + rows("length-20", 20, [0.03, 0.035])
                         + rows("length-80", 80, [0.06, 0.07])
                         + rows("frey2014_exp6-one-way", 40, [0.2, 0.3], coupling="one-way")
                         )[list(MEASURED_COLUMNS)]
    section = measured.build(Inputs(roots=[], measured=table,
                                          measured_profiles=profiles(table)))
    tables = [b for b in section.blocks if b.kind == "table"]
    runs, study = tables
    assert [r[:3] for r in runs.rows] == [["frey2014_exp6", "native", "two-way"],
                                          ["frey2014_exp14", "native", "two-way"],
                                          ["frey2014_exp6", "native", "one-way"]]
    assert runs.rows[0][8] == "0.904"  # Q* 0.06 against 0.0664 measured
    assert runs.rows[2][8] == "3.77"  # the one-way model's 0.25
    # the study: its sweeps and the shipped run of its data at its own length (not EXP14)
    assert [r[0] for r in study.rows] == [20, 40, 80]
    assert study.rows[1][2] == "0.060 ± 0.010"
    assert sum(b.kind == "figure" for b in section.blocks) == 3  # each data's profiles, the study
    assert section.has_data and not any(b.kind == "missing" for b in section.blocks)
    # without the one-way runs, the section says what is missing and how to run it
    coupled = table[table["coupling"] == "two-way"]
    section = measured.build(Inputs(roots=[], measured=coupled,
                                    measured_profiles=profiles(coupled)))
    assert [b.command for b in section.blocks if b.kind == "missing"] == [
        "bedload validate --only measured"]


def test_without_the_stage_the_section_says_how_to_run_it():
    section = measured.build(Inputs(roots=[]))
    assert [b.kind for b in section.blocks] == ["missing"]
    assert section.blocks[0].command == "bedload validate --only measured"
