"""The packed beds' solid fraction against height in section 1: one line a bed, from
constructed analysis outputs (bed.json and bed.csv in the columns bedload.analysis.bed
writes); where no bed.csv with its `solid_fraction` is found, the section says so with
the command that makes it, and draws nothing."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bedload import Scene
from bedload.campaign.check import sections_of
from bedload.report.build import build_report
from bedload.report.inputs import BED_KEYS, collect
from bedload.report.sections import runs as section
from support.synthetic import analysed_run

BEDS = {"lattice-1": ("lattice", 1), "lattice-2": ("lattice", 2),
        "deposition-1": ("deposition", 1)}
MISSING = "the solid fraction of the packed beds against height"


def profile(offset: float) -> pd.DataFrame:
    """A bed.csv: the solid fraction in slabs of 0.25 d, a bed of its own per offset."""
    y = np.arange(-8.0, 1.0, 0.25) + 0.125
    return pd.DataFrame(dict(y_over_d=y, solid_fraction=0.9 / (1.0 + np.exp(4 * (y + offset)))))


def beds(root, bed_csv=profile) -> dict:
    """The analysed runs of BEDS under root, each with its bed.json and the bed.csv that
    bed_csv(offset) gives (none where it gives None); {run's label: its bed.csv}."""
    drawn = {}
    for k, (name, (preparation, seed)) in enumerate(BEDS.items()):
        record = dict.fromkeys(BED_KEYS, 0.5) | dict(preparation=preparation)
        table = bed_csv(0.5 * k)
        analysed_run(root / "beds" / name, Scene().replace(**{
            "fluid.shields": 1.5, "run.seed": seed, "bed.preparation": preparation,
            "time.packing": 1.0}),  # a deposition's least
            files={"bed.json": record} | ({} if table is None else {"bed.csv": table}))
        drawn[f"{preparation}, beds/{name}"] = table
    return drawn


def drawn_figures(monkeypatch) -> list:
    """The matplotlib figures section 1 embeds, kept as they are embedded."""
    figures, embed = [], section.embed
    monkeypatch.setattr(section, "embed", lambda fig, caption: figures.append(fig)
                        or embed(fig, caption))
    return figures


def test_the_solid_fraction_of_every_bed_is_a_line_of_its_own(tmp_path, monkeypatch):
    drawn = beds(tmp_path)
    figures = drawn_figures(monkeypatch)
    built = section.build(collect([tmp_path]))
    assert [b.kind for b in built.blocks].count("figure") == 1 and len(figures) == 1
    assert not [b for b in built.blocks if b.kind == "missing" and MISSING in b.what]
    (ax,) = figures[0].axes
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) == set(drawn)  # labelled by preparation and run, one line a bed
    for name, table in drawn.items():  # the solid fraction against the height
        assert np.array_equal(lines[name].get_xdata(), table["solid_fraction"])
        assert np.array_equal(lines[name].get_ydata(), table["y_over_d"])


def test_the_page_embeds_the_beds_figure_in_section_1(tmp_path):
    beds(tmp_path / "in")
    html = build_report([tmp_path / "in"], tmp_path / "report.html").read_text()
    assert "Inputs that break the contract" not in html
    runs = sections_of(html)[0]["runs"]
    assert runs["images"] == 1 and not [m for m in runs["missing"] if MISSING in m["what"]]
    assert "Solid fraction of each packed bed against height" in runs["text"]


@pytest.mark.parametrize("bed_csv", [lambda offset: profile(offset)[["y_over_d"]],
                                     lambda offset: None],
                         ids=["bed.csv without solid_fraction", "no bed.csv"])
def test_without_a_solid_fraction_profile_the_section_says_it_is_missing(tmp_path, bed_csv):
    beds(tmp_path, bed_csv)
    built = section.build(collect([tmp_path]))
    assert "figure" not in [b.kind for b in built.blocks]
    (missing,) = [b for b in built.blocks if b.kind == "missing" and MISSING in b.what]
    assert missing.command.startswith("bedload analyze RUN_DIR")
