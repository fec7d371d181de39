"""Scene files: defaults, round trip, replace, and every kind of bad input."""

import dataclasses
import hashlib
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

import bedload
from bedload.errors import SceneError
from bedload.keys import reference
from bedload.scene import LATER_KEYS, SECTIONS, Body, Scene
from support.scenes import shipped


def test_reference_scene_loads_with_paper_constants():
    s = shipped("paper_tau0.50")
    assert s.n_particles == 74 and s.n_loose == 69
    assert (s.contact.kn, s.contact.ks, s.contact.eta_n, s.contact.eta_s) == \
        (9.45e6, 2.36e6, 0.4, 0.2)
    assert s.fluid.shields == 0.5 and s.fluid.depth == 0.2
    # m = rho (sigma/rho + C_M) A3 d^3 (eq. 1)
    assert s.mass == pytest.approx(1000 * (2.65 + 0.5) * math.pi / 6 * 0.005**3)
    assert s.inertia == pytest.approx(2650 * math.pi * 0.005**5 / 32)


def test_save_load_round_trip_is_equal_and_resolved(tmp_path):
    s = shipped("collision_pair")
    path = s.save(tmp_path / "s.toml")
    again = bedload.load_scene(path)
    assert again == s and again.hash == s.hash
    text = path.read_text()
    assert "kn = " in text and "en_max = inf" in text  # defaults filled, caps off kept


def test_replace_returns_validated_new_scene():
    s = Scene()
    s2 = s.replace(**{"time.dt": 2e-6, "fluid.shields": 1.5})
    assert (s2.time.dt, s2.fluid.shields) == (2e-6, 1.5) and s.time.dt == 1e-6
    assert s2.hash != s.hash
    with pytest.raises(SceneError, match="time.dt"):
        s.replace(**{"time.dt": -1.0})


@pytest.mark.parametrize("data, message", [
    ({"contact": {"kn_": 1.0}}, r"unknown scene key 'contact.kn_' \(did you mean 'kn'\?\)"),
    ({"fluids": {}}, r"unknown scene section 'fluids' \(did you mean 'fluid'\?\)"),
    ({"contact": {"kn": "stiff"}}, r"'contact.kn': must be float, got str"),
    ({"bed": {"columns": 5.5}}, r"'bed.columns': must be int"),
    ({"fluid": {"enabled": 1}}, r"'fluid.enabled': must be bool"),
    ({"contact": {"kn": -3.0}}, r"'contact.kn': must be > 0"),
    ({"time": {"dt": 0}}, r"'time.dt': must be >= 1e-12"),
    ({"contact": {"kn": math.inf}}, r"'contact.kn': must be finite"),
    ({"fluid": {"exposure": "edge"}}, r"'fluid.exposure': must be one of area, centre"),
    ({"turbulence": {"renewal_time": "long"}}, r"'turbulence.renewal_time'"),
    ({"particles": {"density": 900.0}}, r"not heavier than the fluid"),
    ({"fluid": {"enabled": False}}, r"turbulence needs fluid.enabled"),
    ({"output": {"every": 1e-7}}, r"'output.every'.*shorter than time.dt"),
    ({"bed": {"columns": 8}, "domain": {"width": 0.02}}, r"wider than domain.width"),
    ({"domain": {"width": 0.006}}, r"narrower than two diameters"),
    ({"bed": {"jitter": 0.4}}, r"'bed.jitter': must be <="),
    ({"body": [{"x": 0.0, "y": 0.0}, {"x": 0.001, "y": 0.0}]}, r"overlaps body\[0\]"),
    ({"body": [{"x": 0.0, "y": 0.0, "fixed": True, "vx": 1.0}]}, r"fixed body cannot"),
    ({"body": [{"x": 0.0}]}, r"'body\[0\].y': is required"),
    ({"body": [{"x": 0.0, "y": 0.0, "spin": 1.0}]}, r"unknown scene key 'body\[0\].spin'"),
    ({"bed": {"preparation": "poured"}}, r"'bed.preparation': must be one of lattice, "
     r"deposition"),
    ({"bed": {"preparation": "deposition"}},
     r"^scene key 'time.packing': 0.3 s is too short for a deposition, whose grains fall "
     r"42 d at 0.513 m/s .* give time.packing >= 0.974$"),
    ({"bed": {"preparation": "deposition"}, "fluid": {"enabled": False},
      "turbulence": {"enabled": False}, "time": {"packing": 0.5}},
     r"'time.packing': 0.5 s .* fall 42 d freely"),
    ({"bed": {"preparation": "deposition"}, "time": {"packing": 1.0}, "run": {"gravity": 0.0},
      "fluid": {"shear_velocity": 0.03}}, r"'bed.preparation': \"deposition\" rains"),
    ({"bed": {"preparation": "deposition", "fixed_row": False}, "time": {"packing": 1.0}},
     r"'bed.fixed_row': a deposition rains its grains onto the fixed row"),
])
def test_bad_input_names_the_key(data, message):
    with pytest.raises(SceneError, match=message):
        Scene.from_dict(data)


def test_bad_files(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        bedload.load_scene(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[contact\nkn = 1")
    with pytest.raises(SceneError, match="not valid TOML"):
        bedload.load_scene(bad)


def test_caps_switch_off_with_inf():
    s = Scene().replace(**{"contact.en_max": math.inf, "contact.es_max": math.inf})
    assert s.cap_n is None and s.cap_s is None
    assert Scene().cap_n == 750.0 and Scene().cap_s == 3.5


def test_key_reference_is_current():
    """docs/scene.md is what `bedload keys` prints from the scene definitions."""
    doc = Path(__file__).resolve().parents[2] / "docs" / "scene.md"
    assert doc.read_text() == reference(), "stale: run `bedload keys > docs/scene.md`"


def test_every_key_has_a_unit_and_a_meaning():
    for cls in [*SECTIONS.values(), Body]:
        for f in dataclasses.fields(cls):
            assert f.metadata["doc"] and "unit" in f.metadata, (cls.__name__, f.name)


BODY = [{"x": 0.01, "y": 0.01}]
NO_FLUID = {"fluid": {"enabled": False}, "turbulence": {"enabled": False}}


# Keys that would be ignored: refused with a line naming the key, or accepted and then
# listed as inert in docs/scene.md.
@pytest.mark.parametrize("data, refused, inert", [
    ({"body": BODY, **NO_FLUID, "bed": {"layers": 3}}, "bed.layers", ()),
    ({"body": BODY, **NO_FLUID, "bed": {"jitter": 0.1}}, "bed.jitter", ()),
    ({"body": BODY, **NO_FLUID, "bed": {"fixed_row": False}}, "bed.fixed_row", ()),
    ({"body": BODY, **NO_FLUID, "time": {"packing": 0.1}}, "time.packing", ()),
    ({"body": BODY, "fluid": {"origin_offset": 1.0}}, "fluid.origin_offset", ()),
    ({"body": BODY, **NO_FLUID, "domain": {"width": 0.05}, "bed": {"columns": 7}},
     "bed.columns", ()),
    ({"fluid": {"origin": 0.01}}, "fluid.origin", ()),
    ({"body": BODY, **NO_FLUID, "bed": {"preparation": "deposition"}}, "bed.preparation", ()),
    ({"body": BODY, **NO_FLUID, "bed": {"fixed_heights": "random"}}, "bed.fixed_heights", ()),
    ({"bed": {"fixed_row": False, "fixed_heights": "random"}}, "bed.fixed_heights", ()),
    ({"bed": {"preparation": "deposition", "jitter": 0.1}, "time": {"packing": 1.0}},
     "'bed.jitter' = 0.1 has no effect with bed.preparation = \"deposition\"", ()),
    ({"bed": {"preparation": "deposition", "jitter": 0.05}, "time": {"packing": 1.0}}, None,
     ()),  # its default: a scene that names every key still loads
    ({"run": {"gravity": 0.0}}, "fluid.shear_velocity", ()),
    ({"fluid": {"shields": 1.0, "shear_velocity": 0.03}},
     "'fluid.shields' and 'fluid.shear_velocity'", ()),
    ({"body": BODY, **NO_FLUID, "bed": {"columns": 7}}, None, ()),  # it sets the width
    ({**NO_FLUID, "fluid": {"enabled": False, "shields": 1.5, "depth": 0.1}}, None,
     ("fluid.shields", "fluid.depth")),
    ({"turbulence": {"enabled": False, "renewal_time": 0.01}}, None,
     ("turbulence.renewal_time",)),
    ({"contact": {"mu": 0.0, "ks": 1e6, "es_max": 2.0}}, None, ("contact.ks", "contact.es_max")),
    ({"fluid": {"shields": 0.0, "exposure": "centre"}}, None, ("fluid.exposure",)),
    ({"fluid": {"coupling": "two-way", "ks_over_d": 2.0}}, None, ("fluid.ks_over_d",)),
    ({**NO_FLUID, "fluid": {"enabled": False, "coupling": "two-way", "cell_size": 0.05}},
     None, ("fluid.coupling", "fluid.cell_size")),
    ({"run": {"gravity": 0.0}, "fluid": {"shields": 0.0}}, None, ()),
    ({"run": {"gravity": 0.0}, "fluid": {"shear_velocity": 0.03}}, None, ()),
])
def test_keys_without_effect_are_refused_or_documented(data, refused, inert):
    if refused is not None:
        with pytest.raises(SceneError, match=re.escape(refused)):
            Scene.from_dict(data)
        return
    Scene.from_dict(data)
    doc = reference()
    for key in inert:
        assert re.search(rf"`{re.escape(key)}`[^\n]*\*inert\*", doc), key


def test_shear_velocity_scene_saves_without_shields(tmp_path):
    scene = Scene.from_dict({"run": {"gravity": 0.0}, "fluid": {"shear_velocity": 0.03}})
    assert "shields" not in scene.to_toml()
    assert bedload.load_scene(scene.save(tmp_path / "s.toml")) == scene
    with pytest.raises(SceneError, match="both set the flow"):
        scene.replace(**{"fluid.shields": 1.0})


def test_a_scene_keeps_the_hash_it_had_before_the_later_keys(tmp_path):
    """The keys added after scenes had hashes (bed.preparation, bed.fixed_heights,
    bed.grains, the two-way coupling's)
    are left out of the hash at their defaults, so a scene keeps the hash it had before
    they existed: that of its TOML without them, 22072b1bba6693cd for the shipped
    tau* = 1.5 scene."""
    lattice = shipped("paper_tau1.50")
    text = lattice.to_toml()
    assert 'preparation = "lattice"' in text and 'coupling = "one-way"' in text
    later = re.compile(r"^(preparation|fixed_heights|grains|coupling|coupling_interval|cell_size"
                       r"|drive|slope|depth_from|channel_width) = .*\n", re.M)
    before = later.sub("", text)
    assert len(before.splitlines()) == len(text.splitlines()) - len(LATER_KEYS)
    assert lattice.hash == hashlib.sha256(before.encode()).hexdigest()[:16] == \
        "22072b1bba6693cd"
    raised = lattice.replace(**{"bed.fixed_heights": "random"})
    assert raised.hash != lattice.hash
    rained = lattice.replace(**{"bed.preparation": "deposition", "time.packing": 1.0})
    assert 'preparation = "deposition"' in rained.to_toml() and rained.hash != lattice.hash
    assert bedload.load_scene(rained.save(tmp_path / "s.toml")) == rained
    assert rained.replace(**{"bed.preparation": None}).bed.preparation == "lattice"
    two_way = lattice.replace(**{"fluid.coupling": "two-way"})
    finer = two_way.replace(**{"fluid.cell_size": 0.05})
    assert len({lattice.hash, two_way.hash, finer.hash}) == 3
    assert bedload.load_scene(finer.save(tmp_path / "t.toml")) == finer


TWO_WAY = {"coupling": "two-way"}


@pytest.mark.parametrize("fluid, message", [
    ({"cell_size": 0.05}, "'fluid.cell_size' = 0.05 has no effect with fluid.coupling = "
     "\"one-way\""),
    ({"channel_width": 0.01}, "'fluid.channel_width' = 0.01 has no effect with "
     "fluid.coupling = \"one-way\""),
    ({**TWO_WAY, "slope": 0.01}, "'fluid.slope' = 0.01 has no effect with fluid.drive = "
     "\"shear\""),
    ({**TWO_WAY, "drive": "slope", "slope": 0.01, "shields": 1.5}, "'fluid.shields' = 1.5 "
     "has no effect with fluid.drive = \"slope\""),
    ({**TWO_WAY, "coupling_interval": 1e-7}, "'fluid.coupling_interval': 1e-07 s is shorter "
     "than time.dt"),
    ({**TWO_WAY, "depth": 1e-4}, "'fluid.cell_size': a cell of 0.1 d (0.0005 m) is deeper "
     "than fluid.depth"),
    ({**TWO_WAY, "cell_size": 0.6}, "'fluid.cell_size': must be <= 0.5"),
    ({**TWO_WAY, "coupling": "both"}, "'fluid.coupling': must be one of one-way, two-way"),
])
def test_two_way_keys_are_checked(fluid, message):
    with pytest.raises(SceneError, match=re.escape(message)):
        Scene.from_dict({"fluid": fluid})


def test_a_slope_sets_the_shear_velocity():
    """fluid.drive = "slope": u* = sqrt(g h S), the stress on the bed of a free-surface
    flow; the Shields number is not the control then."""
    scene = Scene.from_dict({"fluid": {**TWO_WAY, "drive": "slope", "slope": 2e-3}})
    assert scene.shear_velocity == pytest.approx(math.sqrt(9.81 * 0.2 * 2e-3), rel=1e-15)
    assert not Scene.from_dict({"fluid": {**TWO_WAY, "drive": "slope"}}).flow_on
    with pytest.raises(SceneError, match="'fluid.slope': drives nothing with run.gravity"):
        Scene.from_dict({"fluid": {**TWO_WAY, "drive": "slope", "slope": 2e-3},
                         "run": {"gravity": 0.0}})


def test_a_two_way_scene_is_refused_by_the_engines_in_one_line(tmp_path):
    """The native model runs a two-way scene (tests/verification/test_two_way.py); YADE
    and LIGGGHTS do not carry the column yet, so `bedload run --engine yade` and `bedload
    generate` refuse it in one line, before writing anything (never running it
    one-way); `bedload check` still reports its time step."""
    path = Scene.from_dict({"fluid": TWO_WAY, "time": {"duration": 0.01}}).save(
        tmp_path / "two_way.toml")
    refusal = ("bedload: error: scene key 'fluid.coupling': \"two-way\" is run by the native "
               "model only (YADE and LIGGGHTS: docs/coupling.md, \"Not done yet\"); run it "
               "natively or use \"one-way\"")
    for argv in (["run", str(path), "--engine", "yade", "--out", str(tmp_path / "run")],
                 ["generate", str(path), "--engine", "yade", "--out", str(tmp_path / "gen")]):
        done = subprocess.run([sys.executable, "-m", "bedload.cli", *argv],
                              capture_output=True, text=True)
        assert done.returncode != 0 and done.stdout == "", argv
        assert done.stderr.strip().splitlines() == [refusal], argv
    assert not (tmp_path / "run").exists() and not (tmp_path / "gen").exists()
    check = subprocess.run([sys.executable, "-m", "bedload.cli", "check", str(path)],
                           capture_output=True, text=True)
    assert check.returncode == 0 and check.stdout.splitlines()[-1].startswith("stable: ")
    for engine in ("yade", "liggghts"):
        with pytest.raises(SceneError, match="is run by the native model only"):
            bedload.run(bedload.load_scene(path), engine=engine, out=tmp_path / engine)
    bedload.load_scene(path).check_runnable(native=True)  # the native model's: no refusal


def test_replace_with_none_restores_the_default():
    """A shipped paper scene (fluid.shields) turned into one of fluid.shear_velocity: None
    unsets shields, where setting shear_velocity alone is refused (both set the flow)."""
    paper = shipped("paper_tau1.50")
    with pytest.raises(SceneError, match="both set the flow"):
        paper.replace(**{"fluid.shear_velocity": 0.05})
    given = paper.replace(**{"fluid.shields": None, "fluid.shear_velocity": 0.05})
    assert given.shear_velocity == 0.05 and "shields" not in given.to_toml()
    assert given.replace(**{"fluid.shear_velocity": None, "fluid.shields": 1.5}) == paper
    assert paper.replace(**{"fluid.shields": None}).fluid.shields == Scene().fluid.shields
    with pytest.raises(SceneError, match=r"unknown scene key 'fluid.shield' \(did you mean"):
        paper.replace(**{"fluid.shield": None})


def test_replace_with_none_removes_the_bodies():
    scene = Scene().with_bodies([Body(x=0.01, y=0.01)])
    assert scene.replace(**{"body": None}).body == ()


def test_with_bodies_and_without_bodies_are_inverse():
    """A bed scene given bodies and then losing them is the bed scene with the keys only
    a bed uses unset; the keys of the change are checked like replace's."""
    paper = shipped("paper_tau1.50")
    placed = paper.with_bodies([Body(x=0.01, y=0.01)], **{"domain.width": 0.05,
                                                           "fluid.origin": 0.002})
    assert placed.domain.width == 0.05 and placed.bed.layers == Scene().bed.layers
    back = placed.without_bodies()
    assert back.body == () and back.domain.width == Scene().domain.width
    assert back.fluid.origin == Scene().fluid.origin
    unset = dict.fromkeys(("bed.layers", "bed.fixed_row", "bed.jitter", "time.packing",
                           "fluid.origin_offset", "bed.preparation"))
    assert back == paper.replace(**unset)
    assert paper.without_bodies() is paper
    with pytest.raises(SceneError, match=r"unknown scene key 'fluid.orign'"):
        paper.with_bodies([Body(x=0.01, y=0.01)], **{"fluid.orign": 0.0})


@pytest.mark.parametrize("fluid, gravity, flow", [
    ({"shields": 0.0}, 9.81, False),  # still water
    ({"shields": 0.5}, 9.81, True),
    ({"shear_velocity": 0.02}, 9.81, True),  # u* given: a flow whatever the default tau*
    ({"shear_velocity": 0.02}, 0.0, True),
    ({"enabled": False}, 9.81, False),
])
def test_a_flow_exists_where_u_star_is_positive(fluid, gravity, flow):
    """The energy guard of the native model is on exactly where no flow feeds energy in."""
    data = {"fluid": fluid, "run": {"gravity": gravity}}
    if fluid.get("enabled") is False:
        data["turbulence"] = {"enabled": False}
    assert Scene.from_dict(data).flow_on == flow


def test_scenes_and_engine_inputs_need_no_kernel():
    """Layers: validating a scene and rendering an engine's input import no numba (the
    kernel, and its threading layer, stay below them)."""
    code = ("import sys, tempfile; import bedload.scene; from bedload import data, engines; "
            "s = bedload.load_scene(data.scene_path('paper_tau0.50')); "
            "[engines.generate(s, e, tempfile.mkdtemp()) for e in ('yade', 'liggghts')]; "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


@pytest.mark.parametrize("changes,default", [
    ({"fluid.drive": "slope", "fluid.slope": 0.1, "fluid.shields": None}, "shear"),
    ({"fluid.depth_from": "bottom"}, "origin")])
def test_a_slope_drive_or_a_depth_from_the_bottom_is_refused_by_the_engines(changes,
                                                                           default):
    """One-way too: the engines' gravity is not tilted and their flow has no floor."""
    scene = bedload.Scene().replace(**changes)
    dotted, value = next(iter(changes.items()))
    scene.check_runnable(native=True)
    with pytest.raises(SceneError, match=f"scene key '{dotted}': \"{value}\" is run by "
                                         f"the native model only.*use \"{default}\""):
        scene.check_runnable()
