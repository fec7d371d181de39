"""Scene files: defaults, round trip, replace, and every kind of bad input."""

import math

import pytest

import bedload
from bedload.errors import SceneError
from bedload.scene import Scene
from helpers import shipped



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
    ({"time": {"dt": 0}}, r"'time.dt': must be > 0"),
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
