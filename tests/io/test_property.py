"""Property: any scene a user can write either runs or is refused with one clear line —
never a traceback."""

import math

import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bedload.cli import main

finite = st.floats(min_value=-1e3, max_value=1e7, allow_nan=False, allow_infinity=False)
anything = st.one_of(finite, st.just(math.inf), st.just(math.nan), st.integers(-5, 50),
                     st.booleans(), st.text(max_size=5))


@st.composite
def scenes(draw):
    """Mostly plausible scenes with now and then a wrong value, type or key."""
    fluid = draw(st.booleans())
    scene = {
        "particles": {"diameter": draw(st.sampled_from([0.005, 0.002, 0.01])),
                      "density": draw(st.sampled_from([2650.0, 1500.0, 800.0]))},
        "bed": {"columns": draw(st.integers(1, 6)), "layers": draw(st.integers(0, 3)),
                "jitter": draw(st.sampled_from([0.0, 0.05, 0.2, 0.5])),
                "preparation": draw(st.sampled_from(["lattice", "deposition"]))},
        "contact": {"kn": draw(st.sampled_from([9.45e6, 1e5, 1e9])),
                    "mu": draw(st.sampled_from([0.5, 0.0]))},
        "fluid": {"enabled": fluid, "shields": draw(st.sampled_from([0.0, 0.5, 5.0]))},
        "turbulence": {"enabled": fluid and draw(st.booleans())},
        "time": {"dt": draw(st.sampled_from([1e-6, 3e-6, 2e-5, 1e-7])),
                 "packing": draw(st.sampled_from([0.0, 2e-4])),
                 "duration": draw(st.sampled_from([0.0, 2e-4]))},
        "output": {"every": draw(st.sampled_from([1e-4, 1e-8]))},
    }
    if draw(st.integers(0, 3)) == 0:  # one wrong value, type or unknown key
        section = draw(st.sampled_from(sorted(scene)))
        key = draw(st.sampled_from(sorted(scene[section]) + ["bogus"]))
        value = draw(anything)
        if isinstance(value, float) and math.isnan(value):
            value = "nan"  # TOML cannot write NaN as a float here; a string is wrong too
        scene[section][key] = value
    return scene


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(scene=scenes())
def test_any_scene_runs_or_is_refused_clearly(tmp_path_factory, capsys, scene):
    folder = tmp_path_factory.mktemp("p")
    path = folder / "s.toml"
    path.write_text(tomli_w.dumps(scene))
    code = main(["run", str(path), "--out", str(folder / "r")])
    err = capsys.readouterr().err
    if code == 0:
        assert err == ""
    else:
        assert code in (1, 2, 3) and "Traceback" not in err
        assert len(err.strip().splitlines()) == 1 and err.startswith("bedload: ")
