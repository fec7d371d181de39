"""Each engine fact is declared once: the engines' names in the registry
(bedload.engines) and nowhere else but the engine modules it names, read from the source
with ast (the package, and the tests' support, which the tests share); each engine
module's own normal rule, inertia, saved-velocity time and log's words; one colour per
code; the rows of the equivalence table in the engines' tables."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import bedload
from bedload import engines
from bedload.crosscheck.figures import code_style
from bedload.crosscheck.tolerances import ROWS
from bedload.crosscheck.variants import ENGINE_EQUIVALENT
from bedload.report import figures as report_figures

PACKAGE = Path(bedload.__file__).parent
SUPPORT = Path(__file__).parents[1] / "support"
# the registry and the engine modules it names: the only places that spell the names;
# and the LIGGGHTS engine's fix, compiled into it from its folder of templates/
DECLARING = {PACKAGE / "engines" / "__init__.py", PACKAGE / "engines" / "fluidfix.py"} | {
    PACKAGE.parent.joinpath(*module.split(".")).with_suffix(".py")
    for module in engines.ENGINES.values()}


def spelled(source: str, names=engines.NAMES) -> list:
    """(line, text) of each string in `source` that is an engine's name, or a list of
    them ("native,yade"): a name a module would have to change if the engine's did."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            words = [w for w in re.split(r"[,\s]+", node.value) if w]
            if words and all(w in names for w in words):
                found.append((node.lineno, node.value))
    return found


def test_the_search_finds_a_name():
    source = 'X = "yade"\nY = {"native": 1}\nZ = "native,liggghts"\n' \
             'W = "a yade log"\nf(engine="liggghts")\n'
    assert sorted(line for line, _ in spelled(source)) == [1, 2, 3, 5]


def test_no_engine_name_is_spelled_out_outside_the_registry_and_the_engine_modules():
    assert all(path.is_file() for path in DECLARING)
    wrong = [(str(path.relative_to(PACKAGE.parent.parent if path.is_relative_to(SUPPORT)
                                   else PACKAGE.parent)), line, text)
             for path in sorted(PACKAGE.rglob("*.py")) + sorted(SUPPORT.rglob("*.py"))
             if path not in DECLARING
             for line, text in spelled(path.read_text())]
    assert not wrong, wrong


def test_each_engine_module_declares_its_own_law():
    for name in engines.EXTERNAL:
        module = engines.engine_module(name)
        assert module.NAME == name
        assert module.NORMAL_RULE in ("paper", "clip")
        assert 0.0 <= module.VELOCITY_SHIFT <= 0.5
        assert module.PARALLEL in module.OPTIONS
        assert callable(module.inertia) and callable(module.divergence)
    # the engine-equivalent law is every engine's rule
    assert {engines.engine_module(n).NORMAL_RULE for n in engines.EXTERNAL} == \
        {ENGINE_EQUIVALENT["contact.normal_rule"]}


def test_the_model_integrates_the_scene_as_written():
    scene = bedload.Scene().replace(**{"contact.normal_rule": "paper"})
    assert engines.normal_rule(engines.NATIVE, scene) == "paper"
    assert engines.inertia(engines.NATIVE, scene) == scene.inertia
    assert engines.velocity_shift(engines.NATIVE) == 0.0


def test_the_equivalence_rows_are_the_engines_tables():
    assert ROWS == engines.equivalence_rows()
    for name in engines.EXTERNAL:
        assert set(engines.engine_module(name).EQUIVALENCE) == set(ROWS)


def test_each_code_has_one_colour_in_every_figure():
    for code in engines.NAMES + ("other",):
        assert report_figures.style(code) == {k: v for k, v in code_style(code).items()
                                              if k != "label"}
    colours = [engines.style(code)["color"] for code in engines.NAMES]
    assert len(set(colours)) == len(colours)
