"""bedload.analysis.measured: a run against measured profiles, on constructed runs whose
profiles are known, and the shipped Frey (2014) data against the paper's Q*."""

import math

import numpy as np
import pytest

from bedload.analysis import measured
from bedload.data import measured_file, measured_names
from bedload.errors import AnalysisError
from support.synthetic import COLUMNS, D, scene, times, tracks, write_result

STEP = 1.0 / 16.0  # d: the data grid of the constructed sets (1 d is 16 steps)
GRID = np.arange(0, 12 * 16 + 1) * STEP  # 0 .. 12 d: every grain inside
V = {1.5: 0.0, 2.5: 0.05, 3.5: 0.2}  # loose layer's centre in the kernel (d) -> vx (m/s)
BOTTOM = 0.5  # d: the channel bottom, the fixed row's centre plane (heights are above it)
RUN_CONFIG = dict(diameter=D, density_ratio=2.65, slope_rad=0.0, gravity=9.81)


def layered_run(tmp_path):
    """Three loose layers of COLUMNS touching grains over a fixed row resting on y = 0,
    each layer at its own constant speed (V)."""
    t = times(0.2)
    heights = np.repeat(list(V), COLUMNS)
    speeds = np.repeat(list(V.values()), COLUMNS)
    x = np.tile((np.arange(COLUMNS) + 0.5) * D, len(V))
    track = tracks(heights.size, t.size, y=(heights * D)[:, None],
                   vx=speeds[:, None], x_unwrapped=x[:, None] + speeds[:, None] * t[None, :])
    return write_result(tmp_path / "run", scene(), t, track, fixed_y=0.5 * D)


def data_of(z, phi, u):
    return measured.Data(np.asarray(z, float), np.asarray(phi, float), np.asarray(u, float))


def compare(result, data, width=D):
    return measured.compare(result, data, channel_width=width, data_config=RUN_CONFIG)


@pytest.fixture
def run(tmp_path):
    return layered_run(tmp_path)


@pytest.fixture
def own(run):
    """The run's own profiles on GRID, as a data set."""
    c = compare(run, data_of(GRID, np.zeros(GRID.size), np.zeros(GRID.size)))
    return c.table["phi_run"].to_numpy(), c.table["u_p_run_m_per_s"].to_numpy()


def test_the_profiles_are_the_spheres_volume_fraction_and_their_speed(run, own):
    phi, u = own
    centre = {h: int(round((h - BOTTOM) / STEP)) for h in V}
    for h, k in centre.items():
        # the slab through a layer's centre line: the spheres' cross-section pi/4 d^2
        # over L W dz with W = d, to O(dz^2)
        assert phi[k] == pytest.approx(math.pi / 4, rel=0.01)
        assert u[k] == pytest.approx(V[h], abs=1e-12)
    fixed = 0  # the fixed row's centre plane is z = 0
    assert phi[fixed] == pytest.approx(math.pi / 4, rel=0.01)  # the fixed row counts
    assert u[fixed] == 0.0
    # a whole grain: the area fraction's integral pi/4 times (2/3)(d / W)
    for width in (D, 6.5e-3 / 6e-3 * D):
        c = compare(run, data_of(GRID, phi, u), width=width)
        layer = (GRID > 2.5) & (GRID < 3.5)
        integral = (c.table["phi_run"].to_numpy()[layer] * STEP).sum()
        assert integral == pytest.approx(math.pi / 4 * (2 / 3) * D / width, rel=0.01)


def test_a_data_set_equal_to_the_run_gives_rms_0_and_equal_q_star(run, own):
    phi, u = own
    r = compare(run, data_of(GRID, phi, u)).record
    assert r["rms_phi"] == pytest.approx(0.0, abs=1e-15)
    assert r["rms_u_p_m_per_s"] == pytest.approx(0.0, abs=1e-15)
    assert r["q_star_run"] == pytest.approx(r["q_star_data"], rel=1e-12)
    assert r["moving_layer_run"] == r["moving_layer_data"]
    # by hand: every grain's volume (pi/6) d^3 times its speed, over L W, over the scale
    flux = math.pi / 6 * D**3 * COLUMNS * sum(V.values()) / (COLUMNS * D * D)
    expected = flux / math.sqrt(1.65 * 9.81 * D**3)
    assert r["q_star_run"] == pytest.approx(expected, rel=1e-9)
    assert r["q_star_run_all"] == pytest.approx(expected, rel=1e-9)
    assert r["q_star_run_err"] == pytest.approx(0.0, abs=1e-12)  # nothing fluctuates
    assert r["run_slope_rad"] == 0.0 and "no slope" in r["run_slope_source"]


def test_the_moving_layer_of_the_layered_run(run, own):
    layer = measured.moving_layer(GRID, *own)
    # u_p reaches 10 % of 0.2 m/s on the slab that the resting and the slow layer share
    # (half of each: 0.025 m/s) at 1.5 d; phi stays above 2 % of its maximum up to the
    # slab at the top of the fast layer, 3.5 d
    assert layer["bed_surface_over_d"] == 1.5
    assert layer["top_over_d"] == 3.5
    assert layer["depth_over_d"] == 2.0
    assert layer["u_p_max_m_per_s"] == pytest.approx(0.2)


def test_phi_scaled_by_1_2(run, own):
    phi, u = own
    r = compare(run, data_of(GRID, 1.2 * phi, u)).record
    inside = (GRID >= 1.5) & (GRID <= 3.5)  # the data's layer: scaling does not move it
    assert r["bedload_layer_over_d"] == [1.5, 3.5]
    assert r["rms_phi"] == pytest.approx(0.2 * math.sqrt(np.mean(phi[inside] ** 2)), rel=1e-9)
    assert r["rms_u_p_m_per_s"] == pytest.approx(0.0, abs=1e-15)
    assert r["q_star_data"] == pytest.approx(1.2 * r["q_star_run"], rel=1e-9)


def test_data_shifted_up_by_one_grain(run, own):
    phi, u = own
    # the data hold the run's profile one diameter higher: at z they read the run at z - 1
    r = compare(run, data_of(GRID + 1.0, phi, u))
    z = GRID + 1.0
    inside = (z >= 2.5) & (z <= 4.5)
    assert r.record["bedload_layer_over_d"] == [2.5, 4.5]
    # the run on the shifted grid is the run on GRID 16 points further up
    run_phi = np.concatenate([phi[16:], np.zeros(16)])
    run_u = np.concatenate([u[16:], np.full(16, np.nan)])
    np.testing.assert_allclose(r.table["phi_run"], run_phi, atol=1e-12)
    expect_phi = math.sqrt(np.mean((run_phi - phi)[inside] ** 2))
    # u_p of the run is not defined where it has no grain (above 3.5 d + a cap): left out
    expect_u = math.sqrt(np.nanmean((run_u - u)[inside] ** 2))
    assert r.record["rms_u_p_points"] == np.isfinite(run_u[inside]).sum() < inside.sum()
    assert r.record["rms_phi"] == pytest.approx(expect_phi, rel=1e-9)
    assert r.record["rms_u_p_m_per_s"] == pytest.approx(expect_u, rel=1e-9)
    assert expect_phi > 0.1 and expect_u > 0.05
    # the same profile higher up carries the same flux
    assert r.record["q_star_data"] == pytest.approx(r.record["q_star_run"], rel=1e-9)


def test_heights_are_from_the_channel_bottom(tmp_path):
    """The heights are above the fixed row's centre plane, y_origin of meta.json added
    back (frames are read from the flow origin). Mutants: y_origin left out, or the
    heights taken from the kernel's y = 0, put the layer half or one grain off."""
    t = times(0.1)
    track = tracks(COLUMNS, t.size, y=1.5 * D, vx=0.1,
                   x_unwrapped=((np.arange(COLUMNS) + 0.5) * D)[:, None] + 0.1 * t[None, :])
    base = write_result(tmp_path / "a", scene(), t, track, fixed_y=0.5 * D)
    import json
    meta = json.loads((base.dir / "meta.json").read_text())
    meta["y_origin"] = 1.0 * D  # the kernel's y = 1.5 d is flow y = 0.5 d
    (base.dir / "meta.json").write_text(json.dumps(meta))
    from bedload.results import open_result
    c = compare(open_result(base.dir), data_of(GRID, np.zeros(GRID.size), np.zeros(GRID.size)))
    phi = c.table["phi_run"].to_numpy()
    # kernel y = 1.5 d, the fixed row's centres at 0.5 d: 1 d above the channel bottom
    assert phi[int(round(1.0 / STEP))] == pytest.approx(math.pi / 4, rel=0.01)
    assert c.record["channel_bottom_over_d"] == pytest.approx(BOTTOM)


@pytest.mark.parametrize("name, paper", [("frey2014_exp6", 0.066), ("frey2014_exp14", 0.136)])
def test_the_shipped_data_give_the_papers_q_star(name, paper):
    """Within 1 %: the paper gives two or three figures (0.066 is 0.0655 .. 0.0665), and
    the rectangle rule of these points and the trapezoid differ by 0.2 %."""
    assert name in measured_names()
    data = measured.read_data(measured_file(name))
    c = measured.FREY2014
    q = measured.q_star(data.edges, data.phi, data.u_p, c["diameter"], c["density_ratio"],
                        c["gravity"], c["slope_rad"])
    assert q == pytest.approx(paper, rel=0.01)
    layer = measured.moving_layer(data.z, data.phi, data.u_p)
    assert 1.0 < layer["depth_over_d"] < 2.0  # a moving layer of a grain or two


def test_bad_data_files(tmp_path):
    with pytest.raises(AnalysisError, match="no such data file"):
        measured.read_data(tmp_path / "none.csv")
    (tmp_path / "cols.csv").write_text("z,phi\n1,0.5\n2,0.5\n3,0.5\n")
    with pytest.raises(AnalysisError, match="no column z_over_d, u_p_m_per_s"):
        measured.read_data(tmp_path / "cols.csv")
    (tmp_path / "order.csv").write_text("z_over_d,phi,u_p_m_per_s\n2,0.5,0\n1,0.5,0\n3,0,1\n")
    with pytest.raises(AnalysisError, match="must increase"):
        measured.read_data(tmp_path / "order.csv")
    (tmp_path / "text.csv").write_text("z_over_d,phi,u_p_m_per_s\n1,a,0\n2,0.5,0\n3,0,1\n")
    with pytest.raises(AnalysisError, match="must hold numbers"):
        measured.read_data(tmp_path / "text.csv")


def test_the_figure_is_not_pyplots(run, own):
    from matplotlib.figure import Figure
    fig = measured.figure(compare(run, data_of(GRID, *own)))
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    import matplotlib.pyplot as plt
    assert not plt.get_fignums()


def test_the_slope_comes_from_fluid_slope_where_the_scene_has_one():
    from bedload import Scene
    sloped = Scene().replace(**{"fluid.coupling": "two-way", "fluid.drive": "slope",
                                "fluid.slope": 0.1})
    angle, source = measured.run_slope(sloped)
    assert angle == pytest.approx(math.asin(0.1)) and "fluid.slope" in source
    assert measured.run_slope(scene())[0] == 0.0


@pytest.mark.parametrize("given, in_scene, width, source", [
    (None, 2 * D, 2 * D, "fluid.channel_width"),
    (None, 0.0, measured.CHANNEL_WIDTH, "Frey's channel"),
    (3 * D, 2 * D, 3 * D, "--channel-width")])
def test_the_channel_width_comes_from_the_option_then_the_scene(tmp_path, given, in_scene,
                                                                width, source):
    """--channel-width, else the scene's fluid.channel_width, else Frey's 6.5 mm; the
    volume fraction follows it (phi of a layer's centre slab is pi/4 d / W). Mutant: the
    scene's width ignored gives Frey's."""
    t = times(0.1)
    track = tracks(COLUMNS, t.size, y=1.5 * D, vx=0.1,
                   x_unwrapped=((np.arange(COLUMNS) + 0.5) * D)[:, None] + 0.1 * t[None, :])
    two_way = scene().replace(**{"fluid.coupling": "two-way", "fluid.channel_width": in_scene})
    result = write_result(tmp_path / "a", two_way, t, track, fixed_y=0.5 * D)
    c = measured.compare(result, data_of(GRID, np.zeros(GRID.size), np.zeros(GRID.size)),
                         channel_width=given, data_config=RUN_CONFIG)
    assert c.record["channel_width_m"] == pytest.approx(width)
    assert c.record["channel_width_source"].startswith(source)
    phi = c.table["phi_run"].to_numpy()
    assert phi[int(round(1.0 / STEP))] == pytest.approx(math.pi / 4 * D / width, rel=0.01)
