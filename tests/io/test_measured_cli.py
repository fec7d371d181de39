"""`bedload compare-data` on the command line: the files it writes and its one-line
errors."""

import json

import numpy as np

from bedload import Scene
from bedload.results import ResultWriter
from support.cli import bedload, one_line_error
from support.scenes import explicit_scene
from support.synthetic import COLUMNS, D, scene, times, tracks, write_result


def bed_run(tmp_path):
    t = times(0.2)
    heights = np.repeat([1.5, 2.5], COLUMNS)
    speeds = np.repeat([0.0, 0.1], COLUMNS)
    x = np.tile((np.arange(COLUMNS) + 0.5) * D, 2)
    track = tracks(heights.size, t.size, y=(heights * D)[:, None], vx=speeds[:, None],
                   x_unwrapped=x[:, None] + speeds[:, None] * t[None, :])
    return write_result(tmp_path / "run", scene(), t, track, fixed_y=0.5 * D).dir


def test_compare_data_writes_its_files(tmp_path):
    run = bed_run(tmp_path)
    out = tmp_path / "cmp"
    proc = bedload("compare-data", str(run), "frey2014_exp6", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "Q* run" in proc.stdout and "data 0.066" in proc.stdout
    for name in ("data_profiles.csv", "data_comparison.json", "figure.png", "figure.svg"):
        assert (out / name).is_file(), name
    record = json.loads((out / "data_comparison.json").read_text())
    assert record["channel_width_m"] == 6.5e-3
    assert abs(record["q_star_data"] - 0.066) < 0.001
    assert "no slope" in record["run_slope_source"]
    header = (out / "data_profiles.csv").read_text().splitlines()[0]
    for column in ("z_over_d", "phi_data", "phi_run", "phi_run_err", "u_p_run_m_per_s",
                   "in_bedload_layer"):
        assert column in header
    # the default output is inside the run, named after the data
    proc = bedload("compare-data", str(run), "frey2014_exp14", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    assert (run / "measured" / "frey2014_exp14" / "data_comparison.json").is_file()


def test_compare_data_errors_are_one_line(tmp_path):
    run = bed_run(tmp_path)
    line = one_line_error(bedload("compare-data", str(run), str(tmp_path / "none.csv")), code=None)
    assert "no such data file" in line
    (tmp_path / "cols.csv").write_text("z,phi\n1,0.5\n2,0.5\n3,0.5\n")
    line = one_line_error(bedload("compare-data", str(run), str(tmp_path / "cols.csv")), code=None)
    assert "no column z_over_d, u_p_m_per_s" in line
    line = one_line_error(bedload("compare-data", str(tmp_path / "nothing"), "frey2014_exp6"), code=None)
    assert "not a run directory" in line
    line = one_line_error(bedload("compare-data", str(run), "frey2014_exp6",
                                  "--channel-width", "-1", "--out", str(tmp_path / "o")), code=None)
    assert "--channel-width" in line
    line = one_line_error(bedload("compare-data", str(run), "frey2014_exp6",
                                  "--data-diameter", "0", "--out", str(tmp_path / "o")), code=None)
    assert "--data-diameter" in line


def test_a_run_without_frames_and_an_explicit_run_are_refused(tmp_path):
    w = ResultWriter(tmp_path / "empty", Scene(), dict(engine="synthetic", y_origin=0.0,
                                                       dt=1e-3))
    w.close("finished", steps=0, wall_time_s=0.0)
    line = one_line_error(bedload("compare-data", str(tmp_path / "empty"), "frey2014_exp6",
                                  "--out", str(tmp_path / "o")), code=None)
    assert "frame" in line
    sc = explicit_scene([dict(x=0.01, y=0.01), dict(x=0.03, y=0.01)])
    t = times(0.01)
    write_result(tmp_path / "explicit", sc, t, tracks(2, t.size, y=0.01,
                                                      x_unwrapped=np.array([[0.01], [0.03]])))
    line = one_line_error(bedload("compare-data", str(tmp_path / "explicit"),
                                  "frey2014_exp6", "--out", str(tmp_path / "o")), code=None)
    assert "explicit-body run" in line


def test_compare_data_has_help():
    proc = bedload("compare-data", "--help")
    assert proc.returncode == 0 and "--channel-width" in proc.stdout
