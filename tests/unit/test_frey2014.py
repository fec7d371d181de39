"""bedload.frey2014: the flume runs' scenes come from the experiment and stated arguments
alone, the shipped files are the family's, and the two runs differ only by their two
inputs and what follows from them."""

from __future__ import annotations

import math

import pytest

from bedload import frey2014, load_scene
from bedload.data import scene_path
from bedload.stability import restitution, stability


@pytest.mark.parametrize("name", sorted(frey2014.RUNS))
def test_the_shipped_scene_is_the_familys(name):
    """reference/scenes/NAME.toml is `frey2014.toml(NAME)`, character for character, and
    loads as the family's scene (a value edited in the file, or in the family, fails)."""
    path = scene_path(name)
    assert path.read_text() == frey2014.toml(name), \
        f"stale: write bedload.frey2014.toml({name!r}) to {path}"
    assert load_scene(path) == frey2014.scene(*frey2014.RUNS[name])


def test_the_values_are_the_experiments():
    s = frey2014.scene(*frey2014.RUNS["frey2014_exp6"])
    assert (s.particles.diameter, s.particles.density, s.particles.inertia) == \
        (0.006, 2500.0, "sphere")
    assert (s.fluid.density, s.fluid.viscosity) == (1000.0, 1e-6)
    assert s.contact.mu == 0.4 and s.fluid.channel_width == 0.0065
    assert s.fluid.slope == pytest.approx(math.sin(0.1), rel=1e-15)
    assert (s.fluid.depth, s.fluid.depth_from, s.fluid.drive) == (0.053, "bottom", "slope")
    assert (s.bed.preparation, s.bed.fixed_heights) == ("deposition", "random")
    assert s.n_loose == round(7.08 * s.bed.columns)
    assert math.isinf(s.contact.en_max) and math.isinf(s.contact.es_max)


def test_kn_is_the_rigid_grain_limit_and_the_dashpot_gives_e_half():
    """kn = 1e4 P d with P the bed's submerged weight per area at its base (computed here
    by hand); the pair's damping ratio gives e = 0.5 under the paper's rule (the inverse
    taken by the family). Mutants: P without the slope's cos, or m* = m, are off."""
    s = frey2014.scene(*frey2014.RUNS["frey2014_exp6"])
    pressure = (2500.0 - 1000.0) * 0.51 * 7.08 * 0.006 * 9.81 * math.cos(0.1)
    assert s.contact.kn == pytest.approx(1e4 * pressure * 0.006, rel=1e-12)
    assert s.contact.kn != pytest.approx(1e4 * pressure / math.cos(0.1) * 0.006, rel=1e-4)
    m_star = 0.5 * s.mass
    zeta = s.contact.eta_n / (2.0 * math.sqrt(m_star * s.contact.kn))
    assert restitution(zeta, "paper") == pytest.approx(0.5, rel=1e-12)
    assert restitution(zeta / math.sqrt(2.0), "paper") != pytest.approx(0.5, rel=1e-3)
    assert s.contact.ks == pytest.approx(s.contact.kn / 4) and \
        s.contact.eta_s == pytest.approx(s.contact.eta_n / 2)


def test_the_step_is_a_quarter_of_the_checks_limit():
    s = frey2014.scene(*frey2014.RUNS["frey2014_exp6"])
    table = stability(s)
    limit = table["dt_crit"].min()
    assert table["stable"].all()
    assert 3.5 < limit / s.time.dt < 4.5


def test_the_runs_differ_by_their_two_inputs_and_what_follows_from_them():
    """EXP6 against EXP14: the flow height, the grains (thickness x length), and kn with
    the damping that the thickness sets through the bed's pressure; nothing else."""
    a = frey2014.scene(*frey2014.RUNS["frey2014_exp6"]).to_dict()
    b = frey2014.scene(*frey2014.RUNS["frey2014_exp14"]).to_dict()
    differ = {f"{section}.{k}" for section in a if isinstance(a[section], dict)
              for k in a[section] if a[section][k] != b[section][k]}
    assert differ == {"fluid.depth", "bed.grains", "contact.kn", "contact.ks",
                      "contact.eta_n", "contact.eta_s"}


def test_another_periodic_length_keeps_the_bed_as_thick():
    keys = frey2014.length_keys(7.08, 80)
    assert keys == {"bed.columns": 80, "bed.layers": 8, "bed.grains": 566}
    s = frey2014.scene(*frey2014.RUNS["frey2014_exp6"]).replace(**keys)
    assert s.n_loose / s.bed.columns == pytest.approx(7.08, abs=0.5 / 80)
