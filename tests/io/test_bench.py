"""`bedload bench --json` runs and prints the records the README documents."""

from __future__ import annotations

import json

from bedload.bench import COLUMNS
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
