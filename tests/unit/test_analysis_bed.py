"""The packed bed's measures on constructed beds with known answers: psi_6 on a perfect
hexagonal lattice and on random points, the solid fraction of a full hexagonal layer,
the surface grains of a staircase; and two mutants of the periodic wrap that the lattice
test must catch (so that it can fail)."""

import math

import numpy as np
import pandas as pd
import pytest

from bedload.analysis import bed
from bedload.analysis.sampling import Grid
from bedload.constants import HEX_LAYER
from bedload.errors import AnalysisError

WIDTH = 10  # d: ten grains to a row, periodic in x
ROWS = 8
BONDS = bed.bonds  # the correct one, kept for the mutants that wrap it


def hexagonal(rows=ROWS, width=WIDTH, y0=0.0):
    """A hexagonal packing of touching unit disks, `rows` rows of `width` grains,
    periodic in x: rows HEX_LAYER apart, each shifted by 1/2 from the one below."""
    k, r = np.meshgrid(np.arange(width), np.arange(rows))
    x = (k + 0.5 * (r % 2) + 0.25).ravel()
    y = (y0 + r * HEX_LAYER).ravel()
    return x, y


def check_lattice():
    """Every grain of the lattice has |psi_6| = 1; those of the inner rows six
    neighbours, those of the top and bottom rows four (none across the seam is lost)."""
    x, y = hexagonal()
    psi, neighbours = bed.psi6(x, y, WIDTH)
    assert np.allclose(np.abs(psi), 1.0, atol=1e-12)
    row = np.round(y / HEX_LAYER).astype(int)
    assert (neighbours[(row > 0) & (row < ROWS - 1)] == 6).all()
    assert (neighbours[(row == 0) | (row == ROWS - 1)] == 4).all()


def test_psi6_is_one_on_a_perfect_hexagonal_lattice():
    check_lattice()


def test_psi6_is_small_on_random_points():
    """Points uniform in a 10 x 10 d box, 12 a d^2: about pi 1.2^2 x 12 = 54 neighbours
    each at random angles, so E|psi_6| ~ sqrt(pi / (4 x 54)) = 0.12 (measured 0.122 with
    this seed, 0.118-0.125 with seeds 0-7); a lattice's is 1."""
    rng = np.random.default_rng(0)
    n = 1200
    x, y = rng.uniform(0, WIDTH, n), rng.uniform(0, 10, n)
    psi, neighbours = bed.psi6(x, y, WIDTH)
    inner = (y > 1.2) & (y < 8.8)
    assert neighbours[inner].mean() == pytest.approx(math.pi * 1.44 * 12, rel=0.1)
    assert np.abs(psi[inner]).mean() < 0.2


def _unwrapped_bonds(x, y, width, cutoff):
    """Mutant: the neighbours found across the seam, their bonds not wrapped."""
    i, j, dx, dy = BONDS(x, y, width, cutoff)
    x = np.asarray(x)
    return i, j, x[j] - x[i], dy


def _no_seam_bonds(x, y, width, cutoff):
    """Mutant: neighbours sought as if the strip were not periodic."""
    return BONDS(x, y, 1e6, cutoff)


@pytest.mark.parametrize("mutant", [_unwrapped_bonds, _no_seam_bonds])
def test_the_lattice_test_catches_a_psi6_without_the_periodic_wrap(monkeypatch, mutant):
    monkeypatch.setattr(bed, "bonds", mutant)
    with pytest.raises(AssertionError):
        check_lattice()


def test_psi6_refuses_a_cutoff_past_half_the_width():
    with pytest.raises(AnalysisError, match="under half the periodic width"):
        bed.psi6([0.5, 1.5], [0.0, 0.0], 2.0)


def test_the_solid_fraction_of_a_full_hexagonal_layer_is_pi_over_2_sqrt3():
    """A slab one layer spacing tall inside the lattice holds one row's disks, whatever
    its offset: pi/4 x WIDTH over WIDTH x sqrt(3)/2, pi / (2 sqrt 3) = 0.9069."""
    x, y = hexagonal()
    exact = math.pi / (2.0 * math.sqrt(3.0))
    for lo in (2.0, 2.3, 3.1):
        phi = bed.solid_fraction(y, WIDTH, Grid(lo, HEX_LAYER, 1))
        assert phi[0] == pytest.approx(exact, rel=1e-12)
    # the profile's slabs, averaged over whole layers, say the same
    grid = Grid(2 * HEX_LAYER, HEX_LAYER / 8, 8 * 4)
    assert bed.solid_fraction(y, WIDTH, grid).mean() == pytest.approx(exact, rel=1e-12)


def test_surface_grains_are_the_highest_of_each_column():
    x = np.array([0.5, 0.5, 1.5, 2.5, 2.6, 3.4])
    y = np.array([0.0, 1.0, 0.3, 0.2, 0.9, 0.4])
    assert bed.surface_grains(x, y, 4.0).tolist() == [1, 2, 4, 5]


def test_a_measured_lattice_bed_is_a_crystal_with_a_flat_surface():
    x, y = hexagonal(rows=6, width=5)
    fixed = y == 0.0
    d = 0.005
    frame = pd.DataFrame(dict(t=0.0, id=np.arange(x.size), x=x * d, y=(y - y.max()) * d,
                              fixed=fixed, ncontact=np.where(fixed, 2, 6)))
    record = bed.measure(frame, 5.0, d, 1.0, "lattice").record
    assert record["psi6_mean"] == pytest.approx(1.0)
    assert record["crystalline_fraction"] == 1.0
    assert record["roughness_d"] == pytest.approx(0.0, abs=1e-12)
    assert record["surface_grains"] == 5 and record["coordination"] == 6.0
    # a surface centre on the flow origin: the disk above k_s/30 = d/30
    phi = (0.5 * math.pi + math.asin(-1 / 15) - 1 / 15 * math.sqrt(1 - 1 / 225)) / math.pi
    assert record["exposure_mean"] == pytest.approx(phi, rel=1e-12)
    assert record["solid_fraction_bulk"] == pytest.approx(math.pi / (2 * math.sqrt(3)),
                                                          rel=0.05)
