"""`bedload bench --json` runs and prints the records the README documents."""

from __future__ import annotations

import json

import pytest

from bedload.bench import COLUMNS, SCALE_STEPS, SCALE_TARGETS, Record, cases, scale_ratios
from bedload.cli import main


def test_bench_json_records(capsys):
    assert main(["bench", "--quick", "--json", "--case", "collision-only",
                 "--case", "packing-only"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert {r["case"] for r in records} == {"collision-only", "packing-only"}
    for r in records:
        assert tuple(r) == COLUMNS
        assert r["code"] == "native" and r["n"] == 74 and r["threads"] == 1
        assert 0 < r["ns_per_particle_step"] < 1e4
        assert 100 < r["state_bytes_per_particle"] < 1024  # the 1 kB bound


def test_bench_rounds_run_each_case_that_many_times(monkeypatch, capsys):
    """--rounds N measures each case N times, the fastest kept; fewer than one is a
    one-line error (the mutant: the option ignored, two rounds always)."""
    from bedload import bench
    measured = []
    real = bench._measure

    def counting(*args, **kwargs):
        measured.append(args[1])
        return real(*args, **kwargs)

    monkeypatch.setattr(bench, "_measure", counting)
    assert main(["bench", "--quick", "--json", "--case", "collision-only",
                 "--rounds", "1"]) == 0
    assert measured == ["collision-only"]
    capsys.readouterr()
    assert main(["bench", "--quick", "--case", "collision-only", "--rounds", "0"]) != 0
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err] and "--rounds 0" in err


def _record(case, n, ns, threads=1):
    return Record(case=case, code="native", n=n, steps=SCALE_STEPS, wall_s=1.0,
                  ns_per_particle_step=ns, state_bytes_per_particle=300.0, peak_rss_mb=1.0,
                  threads=threads)


def test_scale_cases_run_one_state_at_every_size():
    scale = [c for c in cases(quick=False) if c[0].startswith("scale-")]
    assert {c[3] for c in scale} == {SCALE_STEPS}  # the same steps from the same start
    assert {c[2] for c in scale} == {1, 10, 100, 1352}
    assert {c[4] for c in scale if c[2] == 1352} == {1, 2}
    for name, changes, copies, steps, threads, runs in scale:
        assert name == f"scale-{74 * copies}"
        assert 1 <= runs <= 10 and (runs == 1) == (copies >= 100)


def test_scale_ratios_against_their_targets():
    records = [_record("scale-74", 74, 40.0), _record("scale-100048", 100048, 50.0),
               _record("scale-100048", 100048, 25.0, threads=2), _record("paper", 74, 1.0)]
    (size, r_size, t_size, met_size), (threads, r_thr, t_thr, met_thr) = \
        scale_ratios(records)
    assert (r_size, t_size, met_size) == (1.25, SCALE_TARGETS["size"], False)
    assert (r_thr, t_thr, met_thr) == (2.0, SCALE_TARGETS["threads"], True)
    assert "74" in size and "100048" in size and "100048" in threads


def test_the_two_way_ratio_is_the_paper_case_coupled_over_one_way():
    """1.12 is within the 15 % the column may add, 1.3 is not; without the coupled case
    there is no ratio."""
    for coupled, met in ((56.0, True), (65.0, False)):
        records = [_record("paper", 74, 50.0), _record("paper-two-way", 74, coupled)]
        ((what, ratio, target, ok),) = scale_ratios(records)
        assert (ratio, target, ok) == (pytest.approx(coupled / 50.0), 1.15, met)
        assert what == "two-way coupling, paper bed"
    assert scale_ratios([_record("paper", 74, 50.0)]) == []
