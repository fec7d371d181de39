"""The small tables of a campaign's output, copied where they can be committed.

    python -m bedload.campaign.summary CAMPAIGN_DIR DEST

writes into DEST (validation/README.md, "The committed summary"):

    campaign.json, extremes.csv, bench.json        as the campaign wrote them
    work_precision/CASE.csv                        each known answer's work_precision.csv
    crosscheck/cells.csv, crosscheck/records.csv   the cross-check's tables
    crosscheck/stiffness/boundary.csv              the observed stability boundaries
    crosscheck/suites.json                         its summary.json without the records,
                                                   cells and runs (the tables above)
    mutants/mutants.json, mutants/mutants.csv      the mutation score (stage mutants)
    threshold/threshold.csv, thresholds.csv        q* against tau* of each bed, and its
                                                   threshold of motion (stage threshold)
    threshold/BED/tauT/transport.csv, sweep_claims.csv   each of its sweeps' tables
    convergence/convergence.csv                    q* against the width and the depth
                                                   (stage convergence)
    measured/measured.csv, measured_profiles.csv   the flume runs against their data
                                                   (stage measured)
    sweep-NAME/transport.csv, sweep_claims.csv     each sweep's tables
    sensitivity.csv                                q* of each sensitivity variant and case,
                                                   its change from the paper's case

Absolute paths in them are written relative: under CAMPAIGN_DIR as CAMPAIGN_DIR was
given, under the package's folder as `bedload/...`, under the temporary folder as
`<tmp>/...`. A file the campaign did not write is left out and named on stderr.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

import pandas as pd

from ..analysis.sensitivity import BASE  # the sensitivity stage's sweep of the paper's cases
from ..results import atomic_write

PACKAGE = Path(__file__).resolve().parents[1]
COPIED = ("campaign.json", "extremes.csv", "bench.json", "crosscheck/cells.csv",
          "crosscheck/records.csv", "crosscheck/stiffness/boundary.csv",
          "mutants/mutants.json", "mutants/mutants.csv", "threshold/threshold.csv",
          "threshold/thresholds.csv", "convergence/convergence.csv", "measured/measured.csv",
          "measured/measured_profiles.csv")
TABLES_OF_THE_SUMMARY = ("records", "cells", "runs")
SWEEP_TABLES = ("transport.csv", "sweep_claims.csv")
SENSITIVITY_COLUMNS = ("engine", "case", "shields", "seeds", "q_star", "q_star_err",
                       "q_star_crossings", "q_star_crossings_err")


def relative(text: str, campaign: Path, given: str) -> str:
    """`text` with the absolute paths of this machine written relative (module
    docstring)."""
    for prefix, replacement in ((str(campaign.resolve()), given),
                                (str(PACKAGE), "bedload"),
                                (str(Path(tempfile.gettempdir()).resolve()), "<tmp>")):
        text = text.replace(prefix, replacement)
    return text


def sensitivity_table(campaign: Path) -> pd.DataFrame:
    """q* of each variant's sweep (its seeds' mean, transport.csv) beside the paper's
    sweep of the same case: the change and its error (the two errors combined), and
    the change relative to the paper's q*."""
    tables = []
    for path in sorted(campaign.glob("sensitivity/*/transport.csv")):
        table = pd.read_csv(path)
        tables.append(table[[c for c in SENSITIVITY_COLUMNS if c in table]].assign(
            variant=path.parent.name))
    columns = ["variant", *SENSITIVITY_COLUMNS, "change", "change_err", "relative_change"]
    if not tables:
        return pd.DataFrame(columns=columns)
    table = pd.concat(tables, ignore_index=True)
    base = table.loc[table["variant"] == BASE, ["engine", "case", "q_star", "q_star_err"]]
    joined = table.merge(base, on=["engine", "case"], how="left", suffixes=("", "_base"))
    table["change"] = joined["q_star"] - joined["q_star_base"]
    table["change_err"] = (joined["q_star_err"] ** 2 + joined["q_star_err_base"] ** 2) ** 0.5
    # relative to a q* that is not zero within two of its errors only (at tau* = 0.05
    # nothing moves)
    moving = joined["q_star_base"].abs() > 2 * joined["q_star_err_base"]
    table["relative_change"] = (table["change"] / joined["q_star_base"]).where(moving)
    return table[columns]


def write_summary(campaign: Path, dest: Path, given: str | None = None) -> list[str]:
    """Copy the summary of `campaign` into `dest`; the names of the files left out."""
    given = given or str(campaign)
    texts, missing = {}, []
    for name in COPIED:
        path = campaign / name
        if path.exists():
            texts[name] = path.read_text()
        else:
            missing.append(name)
    for path in sorted(campaign.glob("work_precision/*/work_precision.csv")):
        texts[f"work_precision/{path.parent.name}.csv"] = path.read_text()
    summary = campaign / "crosscheck" / "summary.json"
    if summary.exists():
        record = json.loads(summary.read_text())
        suites = {k: v for k, v in record.items() if k not in TABLES_OF_THE_SUMMARY}
        texts["crosscheck/suites.json"] = json.dumps(suites, indent=1, sort_keys=True) + "\n"
    else:
        missing.append("crosscheck/summary.json")
    for sweep in sorted(p.parent for p in campaign.glob("sweep/*/sweep.json")):
        for name in SWEEP_TABLES:
            if (sweep / name).exists():
                texts[f"sweep-{sweep.name}/{name}"] = (sweep / name).read_text()
    for sweep in sorted(p.parent for p in campaign.glob("threshold/*/*/sweep.json")):
        for name in SWEEP_TABLES:
            if (sweep / name).exists():
                rel = sweep.relative_to(campaign)
                texts[f"{rel}/{name}"] = (sweep / name).read_text()
    sensitivity = sensitivity_table(campaign)
    if len(sensitivity):
        texts["sensitivity.csv"] = sensitivity.to_csv(index=False)
    if dest.exists():
        shutil.rmtree(dest)  # a summary is of one campaign: none of an earlier one stays
    for name, text in texts.items():
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        data = relative(text, campaign, given).encode()
        atomic_write(target, lambda fh, data=data: fh.write(data))
    return missing


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m bedload.campaign.summary CAMPAIGN_DIR DEST", file=sys.stderr)
        return 2
    campaign, dest = Path(argv[0]), Path(argv[1])
    if not (campaign / "campaign.json").exists():
        print(f"bedload: {campaign} holds no campaign.json (bedload validate --out "
              f"{campaign} writes one)", file=sys.stderr)
        return 1
    for name in write_summary(campaign, dest, argv[0]):
        print(f"bedload: {campaign / name} not found: left out of the summary",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
