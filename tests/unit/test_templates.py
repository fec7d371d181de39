"""The generated engine inputs (docs/engines.md): which blocks a scene renders and which
it leaves out, the header, the parameter mapping written into them, the initial bodies,
and the equivalence table. No engine is run here."""

from __future__ import annotations

import ast
import importlib.resources
import math
import re
from pathlib import Path

import numpy as np
import pytest

import bedload
from bedload import engines
from bedload.placement import initial_bodies
from support.scenes import D, explicit_scene

BLOCK = re.compile(r"^\s*# \[block\] (\w+)", re.M)
ALL_BLOCKS = {"particles", "periodic", "contact", "friction", "planar", "fixed", "gravity",
              "added_mass", "drag", "flow", "turbulence", "packing", "origin", "sheared",
              "outputs"}


def packing_scene():
    """A bed packing without fluid."""
    return bedload.Scene().replace(**{"fluid.enabled": False, "turbulence.enabled": False,
                                      "time.packing": 0.1, "time.duration": 0.0})


def collision_scene():
    return explicit_scene([dict(x=0.01, y=0.01, vx=0.1), dict(x=0.01 + D + 1e-5, y=0.01)])


def sheared_scene():
    return bedload.Scene()


def generate(scene, engine, tmp_path):
    paths = engines.generate(scene, engine, tmp_path / engine)
    main = paths[0].read_text()
    return paths, main, set(BLOCK.findall(main)) & ALL_BLOCKS


@pytest.mark.parametrize("engine", engines.EXTERNAL)
def test_packing_scene_has_no_fluid_blocks(engine, tmp_path):
    _, text, blocks = generate(packing_scene(), engine, tmp_path)
    assert blocks == ALL_BLOCKS - {"drag", "flow", "turbulence", "added_mass", "origin"}
    for absent in ("fix drag", "bedload/fluid", "DRAG_QUAD", "FLOW", "normal(",
                   "store/state 1 v_ue"):
        assert absent not in text


ABSENT_WITHOUT_GRAVITY_AND_BED = {"yade": ("gravity=", "Y_ORIGIN", "DRAG_QUAD"),
                                  "liggghts": ("fix gravity", "fix frozen", "fix drag",
                                               "y_origin", "group fixed")}


@pytest.mark.parametrize("engine", engines.EXTERNAL)
def test_collision_scene_has_no_gravity_and_no_bed(engine, tmp_path):
    _, text, blocks = generate(collision_scene(), engine, tmp_path)
    assert blocks == {"particles", "periodic", "contact", "friction", "planar", "sheared",
                      "outputs"}
    for absent in ABSENT_WITHOUT_GRAVITY_AND_BED[engine]:
        assert absent not in text


@pytest.mark.parametrize("engine", engines.EXTERNAL)
def test_sheared_scene_has_every_block(engine, tmp_path):
    paths, _, blocks = generate(sheared_scene(), engine, tmp_path)
    assert blocks == ALL_BLOCKS
    assert all(p.is_file() for p in paths)


@pytest.mark.parametrize("engine", engines.EXTERNAL)
def test_friction_and_turbulence_left_out_when_off(engine, tmp_path):
    scene = sheared_scene().replace(**{"contact.mu": 0.0, "turbulence.enabled": False})
    _, text, blocks = generate(scene, engine, tmp_path)
    assert blocks == ALL_BLOCKS - {"friction", "turbulence"}
    assert "normal(" not in text and "standard_normal" not in text


@pytest.mark.parametrize("engine", engines.EXTERNAL)
def test_every_generated_file_has_the_header(engine, tmp_path):
    scene = sheared_scene()
    paths = engines.generate(scene, engine, tmp_path)
    for path in paths:
        head = "\n".join(path.read_text().splitlines()[:3])
        assert f"bedload {bedload.__version__}" in head, path.name
        assert scene.hash in head, path.name
        assert "generated" in head.lower(), path.name


def test_yade_script_parses_as_python(tmp_path):
    for scene in (packing_scene(), collision_scene(), sheared_scene()):
        paths = engines.generate(scene, "yade", tmp_path / scene.hash)
        ast.parse(paths[0].read_text())


def test_contact_parameters_are_mapped(tmp_path):
    """YADE's Ip2 puts the two materials in series, so each gets 2x the
    contact's kn, ks, cn, cs; LIGGGHTS gets them as they are, damping absolute."""
    scene = sheared_scene().replace(**{"contact.kn": 1.25e7, "contact.ks": 3.5e6,
                                       "contact.eta_n": 0.75, "contact.eta_s": 0.125,
                                       "contact.mu": 0.4})
    y = engines.generate(scene, "yade", tmp_path / "y")[0].read_text()
    for key, value in (("kn", 1.25e7), ("ks", 3.5e6), ("cn", 0.75), ("cs", 0.125)):
        assert f"{key}=2.0 * {value!r}" in y
    assert f"frictionAngle=math.atan({0.4!r})" in y
    deck = engines.generate(scene, "liggghts", tmp_path / "l")[0].read_text()
    assert "absolute_damping on limitForce on" in deck
    for prop, value in (("kn", 1.25e7), ("kt", 3.5e6), ("gamman_abs", 0.75),
                        ("gammat_abs", 0.125), ("coefficientFriction", 0.4)):
        assert f"property/global {prop} peratomtypepair 2" + f" {value!r}" * 4 in deck


def test_added_mass_and_buoyancy_in_density_and_gravity(tmp_path):
    scene = sheared_scene()
    p, rho, cm, g = (scene.particles.density, scene.fluid.density, scene.fluid.added_mass,
                     scene.run.gravity)
    density, g_eff = p + cm * rho, g * (p - rho) / (p + cm * rho)
    assert density * math.pi / 6 * D**3 == pytest.approx(scene.mass, rel=1e-14)
    assert density * math.pi / 6 * D**3 * g_eff == pytest.approx(scene.weight, rel=1e-14)
    y = engines.generate(scene, "yade", tmp_path / "y")[0].read_text()
    assert f"DENSITY = {density!r}" in y and f"gravity=(0.0, -{g_eff!r}, 0.0)" in y
    deck, data = (f.read_text() for f in engines.generate(scene, "liggghts", tmp_path / "l")[:2])
    assert f"gravity {g_eff!r} vector 0.0 -1.0 0.0" in deck
    assert f" {density!r} " in data


def deposition_scene():
    return bedload.Scene().replace(**{"bed.preparation": "deposition", "time.packing": 1.0})


@pytest.mark.parametrize("scene", [sheared_scene(), deposition_scene(), collision_scene()],
                         ids=["bed", "deposition", "bodies"])
def test_initial_bodies_are_written(scene, tmp_path):
    """Every code starts from bedload.placement's bodies: a deposition's random start too."""
    b = initial_bodies(scene)
    y = engines.generate(scene, "yade", tmp_path / "y")[0].read_text()
    ys = ast.literal_eval(re.search(r"^Y = (\[.*\])$", y, re.M).group(1))
    assert np.array_equal(ys, b.y)
    data = engines.generate(scene, "liggghts", tmp_path / "l")[1].read_text()
    atoms = data.split("Atoms\n\n")[1].split("\n\n")[0].splitlines()
    rows = np.array([r.split() for r in atoms], dtype=float)
    assert np.array_equal(rows[:, 0], np.arange(len(b)) + 1)
    assert np.array_equal(rows[:, 5], b.y)
    assert np.array_equal(rows[:, 4] + rows[:, 7] * scene.width, b.x)
    assert np.array_equal(rows[:, 1] == 2, b.fixed)


def test_templates_ship_inside_the_package():
    """The templates are package data (bedload/templates), so a wheel finds them too."""
    root = importlib.resources.files("bedload") / "templates"
    for name in ("yade/script.py.j2", "liggghts/in.liggghts.j2", "liggghts/bodies.data.j2",
                 "common/header.j2"):
        assert (root / name).is_file(), name


ELEMENTS = {"normal_spring", "spring_caps", "no_tension", "slip_rule", "inertia",
            "added_mass", "buoyancy", "drag_law", "log_law_flow", "turbulence",
            "periodicity", "planar_constraint", "fixed_row"}


@pytest.mark.parametrize("engine", engines.EXTERNAL)
def test_equivalence_table_covers_the_model(engine):
    table = engines.equivalence(engine)
    assert ELEMENTS <= set(table)
    for row in table.values():
        assert row["treatment"] in ("exact", "approximated", "absent")
        assert row["how"]
    text = engines.explain(engine)
    assert all(element in text for element in ELEMENTS)


def test_equivalence_resolved_for_a_scene():
    clip = sheared_scene().replace(**{"contact.normal_rule": "clip"})
    assert engines.equivalence("yade", clip)["no_tension"]["treatment"] == "exact"
    assert engines.equivalence("yade", sheared_scene())["no_tension"]["treatment"] \
        == "approximated"
    dry = packing_scene()
    for engine in engines.EXTERNAL:
        table = engines.equivalence(engine, dry)
        assert table["drag_law"]["treatment"] == "unused"
        assert table["turbulence"]["treatment"] == "unused"
    # LIGGGHTS integrates the sphere inertia of the data-file density
    sphere = dry.replace(**{"particles.inertia": "sphere"})
    assert engines.equivalence("liggghts", sphere)["inertia"]["treatment"] == "exact"
    assert engines.equivalence("liggghts", dry)["inertia"]["treatment"] == "approximated"
    assert engines.equivalence("yade", dry)["inertia"]["treatment"] == "exact"
    # a two-way scene's fluid column is absent from both engines' inputs (they refuse it)
    two_way = sheared_scene().replace(**{"fluid.coupling": "two-way"})
    for engine in engines.EXTERNAL:
        assert engines.equivalence(engine, two_way)["log_law_flow"]["treatment"] == "absent"
        assert engines.equivalence(engine, sheared_scene())["log_law_flow"]["treatment"] \
            == "exact"


def test_unknown_engine_is_one_clear_error(tmp_path):
    with pytest.raises(bedload.BedloadError, match="unknown engine"):
        engines.generate(sheared_scene(), "lammps", tmp_path)


# the developers' briefing and paths outside the repository: never named in what a user gets
OUTSIDE = re.compile(r"DESIGN\.md|EXTERNAL\.md|STYLE\.md|\.\./|/work/|shared/")


@pytest.mark.parametrize("engine", engines.EXTERNAL)
def test_generated_files_name_nothing_outside_the_repository(engine, tmp_path):
    for scene in (packing_scene(), collision_scene(), sheared_scene()):
        for path in engines.generate(scene, engine, tmp_path / scene.hash):
            found = OUTSIDE.search(path.read_text())
            assert found is None, (path.name, found and found.group())


def shipped_texts():
    """(name, text) of the package's sources and templates, and (in a checkout) docs/,
    README.md and validation/README.md."""
    root = Path(str(importlib.resources.files("bedload")))
    sources = [*(root / "templates").rglob("*"), *root.rglob("*.py")]
    checkout = root.parent
    sources += [*(checkout / "docs").glob("*.md"), checkout / "README.md",
                checkout / "validation" / "README.md"]
    texts = [(str(p.relative_to(checkout)), p.read_text()) for p in sources if p.is_file()]
    assert len(texts) > 50
    return texts


def test_package_and_docs_name_nothing_outside_the_repository():
    for name, text in shipped_texts():
        found = OUTSIDE.search(text)
        assert found is None, (name, found and found.group())


# History, which belongs in the git log, not in what a user reads: this project's issues
# by number ("issue 14", "issues 14", "#14") and commits by hash (7 to 40 lower-case hex
# digits with at least one letter and one digit). Not history: another project's issue
# named with the project ("Numba issue 4807"); "#" and digits in a stylesheet (a colour);
# a number in exponent form (1e1000000); a hex literal (0x...: no word boundary after
# the x); a scene's hash, written after the word "hash" (scene_hash = "...").
ISSUE = re.compile(r"(?<!numba )\bissues? #?\d+\b|(?<![\w&#])#\d+\b", re.IGNORECASE)
COMMIT = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])(?!\d+e\d+\b)[0-9a-f]{7,40}\b")


def history(name: str, text: str) -> str | None:
    """The first issue number or commit hash in `text`, or None."""
    issues = (m for m in ISSUE.finditer(text)
              if not (m.group().startswith("#") and ".css" in name))
    commits = (m for m in COMMIT.finditer(text)
               if "hash" not in text[max(0, m.start() - 16):m.start()].lower())
    found = next(issues, None) or next(commits, None)
    return found and found.group()


@pytest.mark.parametrize("text", [
    "(`validation/summary/bench.json`, `bedload validate`, commit 52ba9dc); ns per",
    "twice at e86a1c9 (the same kernel)", "the rows changed by issue 14", "see #23",
    "Issues 18 and 22", "# measured at 015db1b0c8e2f4a6b8d0e2f4a6b8d0e2f4a6b8d0"])
def test_history_is_recognised(text):
    assert history("README.md", text) is not None


@pytest.mark.parametrize("name, text", [
    ("README.md", "(Numba issue 4807, open in 0.68)"), ("README.md", "the issue's forms"),
    ("report/style.css.j2", "color: #222; border: 2px solid #456;"),
    ("README.md", "kn = 9450000.0"), ("README.md", "1e1000000 grains"),
    ("rng.py", "mix = 0x9e3779b97f4a7c15"), ("README.md", "deadbeef or 1234567"),
    ("README.md", 'scene_hash = "3f2a9c0d1e4b5a67"'), ("README.md", "hash 3f2a9c0d1e4b5a67")])
def test_history_pattern_spares(name, text):
    assert history(name, text) is None


def test_package_and_docs_cite_no_issue_or_commit():
    """Code and docs say what is, and which command measures a number; which commit
    made it, or which issue asked for it, is the git log's."""
    for name, text in shipped_texts():
        assert history(name, text) is None, (name, history(name, text))


def test_liggghts_writes_both_routes(tmp_path):
    """The plain deck for stock liggghts and, beside it, the fix route's deck with the
    launcher's source and, with a fluid, the flow table the fix reads."""
    names = [p.name for p in engines.generate(sheared_scene(), "liggghts", tmp_path / "a")]
    assert names == ["in.liggghts", "bodies.data", "in.bedload.liggghts",
                     "bedload_liggghts.cpp", "flow_table.txt"]
    fix = (tmp_path / "a" / "in.bedload.liggghts").read_text()
    plain = (tmp_path / "a" / "in.liggghts").read_text()
    assert set(BLOCK.findall(fix)) & ALL_BLOCKS == ALL_BLOCKS
    assert "bedload/fluid" in fix and "variable ue atom" not in fix
    assert "bedload/fluid" not in plain and "variable ue atom" in plain
    assert "bedload/leapfrog" in fix and "bedload/leapfrog" not in plain
    dry = engines.generate(packing_scene(), "liggghts", tmp_path / "b")
    assert [p.name for p in dry] == ["in.liggghts", "bodies.data", "in.bedload.liggghts",
                                     "bedload_liggghts.cpp"]
    assert "bedload/fluid" not in dry[2].read_text()


def test_routes_have_their_own_equivalence_rows():
    scene = sheared_scene()
    fix = engines.equivalence("liggghts", scene)
    deck = engines.equivalence("liggghts", scene, route="deck")
    for row in ("drag_law", "log_law_flow", "turbulence"):
        assert fix[row]["treatment"] == "exact", row
    assert deck["log_law_flow"]["treatment"] == "approximated"
    assert "knots" in deck["log_law_flow"]["how"]
    assert "route deck" in engines.explain("liggghts", scene, route="deck")
    with pytest.raises(bedload.BedloadError, match="route 'tube' is unknown"):
        engines.equivalence("liggghts", route="tube")
    with pytest.raises(bedload.BedloadError, match="yade takes no option route"):
        engines.equivalence("yade", route="fix")


def test_the_fluid_fix_draws_with_the_generator_constants():
    """The compiled fix spells out the counter-based generator's constants
    (bedload.draws); the YADE script is rendered with them."""
    from bedload import draws
    from bedload.engines import fluidfix
    source = fluidfix.source_text()
    for name in ("GOLDEN", "STREAM", "MIX_1", "MIX_2"):
        assert f"0x{getattr(draws, name):X}ULL" in source, name
