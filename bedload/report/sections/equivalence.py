"""The equivalence table of each engine (bedload.engines.equivalence),
resolved for the campaign's scenes: how YADE and LIGGGHTS treat each element of the
model, scene by scene where the scene decides."""

from __future__ import annotations

from ...engines import EXTERNAL, equivalence
from ..page import Cell, Missing, Section, Table
from .stability import scenes as known_scenes

ANCHOR = "equivalence"
TITLE = "Equivalence of the engines"
CSS = {"exact": "pass", "approximated": "warn", "absent": "fail", "unused": ""}


def build(inputs) -> Section:
    section = Section(ANCHOR, TITLE,
                      "How each engine treats each element of the model "
                      "(bedload.engines.equivalence, also `bedload generate --explain`): "
                      "exact, approximated, absent, or unused where the scene has no such "
                      "block; resolved for every scene of the report. Scenes that resolve "
                      "alike share a column.")
    scenes = known_scenes(inputs)
    if not scenes:
        return section.add(Missing("scenes", "bedload run SCENE --out DIR  (or bedload "
                                   "validate)"))
    for engine in EXTERNAL:
        section.add(*_engine_tables(engine, scenes))
    return section


def _engine_tables(engine: str, scenes: dict) -> list:
    """The treatment of each element, one column per group of scenes that resolve alike;
    then what each scene adds to an element's `how`, scenes with the same words together."""
    generic = equivalence(engine)
    columns = {}  # treatments -> scene names
    notes = {}  # (element, note) -> scene names
    for name, scene in scenes.items():
        table = equivalence(engine, scene)
        treatments = tuple(table[k]["treatment"] for k in generic)
        columns.setdefault(treatments, []).append(name)
        for element, row in table.items():
            if row["how"] != generic[element]["how"]:
                note = row["how"].removeprefix(generic[element]["how"]).lstrip("; ")
                notes.setdefault((element, note), []).append(name)
    rows = [[element, *[Cell(t[k], CSS.get(t[k], "")) for t in columns], row["how"]]
            for k, (element, row) in enumerate(generic.items())]
    return [Table(["element", *[", ".join(names) for names in columns.values()], "how"], rows,
                  f"{engine}: how each element of the model is treated, by scene"),
            Table(["element", "scenes", "for these scenes"],
                  [[element, ", ".join(names), note] for (element, note), names in notes.items()],
                  f"{engine}: what the scenes' own options decide")]
