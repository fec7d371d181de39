"""The command line: exit codes and one-line errors, never a traceback."""

import subprocess
import sys

import pytest



def bedload(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bedload.cli", *args], capture_output=True,
                          text=True, cwd=cwd)


def one_line_error(proc):
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    return lines[0]


def test_check_flags_the_papers_time_step():
    ok = bedload("check", "paper_tau0.50.toml")
    assert ok.returncode == 0 and "stable: dt = 1e-06" in ok.stdout
    bad = bedload("check", "paper_table1_dt.toml")
    assert bad.returncode == 1
    assert "unstable: dt = 2e-05 s against dt_crit = 3.65e-06 s (bed lattice mode)" in bad.stderr
    for kind in ("pair", "fixed", "bed", "drag"):
        assert kind in bad.stdout


def test_run_refuses_unstable_scene_without_force(tmp_path):
    proc = bedload("run", "paper_table1_dt.toml", "--out", str(tmp_path / "r"))
    assert "is past dt_crit" in one_line_error(proc) and proc.returncode == 1
    assert not (tmp_path / "r").exists()


def test_forced_unstable_run_blows_up_cleanly_and_keeps_frames(tmp_path):
    out = tmp_path / "r"
    proc = bedload("run", "paper_table1_dt.toml", "--out", str(out), "--force")
    line = one_line_error(proc)
    assert proc.returncode == 3 and line.startswith("bedload: error: blow-up at t = ")
    assert "past dt_crit" in line and "particle" in line
    import bedload as bl
    result = bl.open_result(out)
    assert result.meta["status"] == "blown-up" and len(result.frames) > 0


@pytest.mark.parametrize("content, message", [
    ("[contact]\nkn_ = 1.0\n", "unknown scene key 'contact.kn_' (did you mean 'kn'?)"),
    ("[time]\ndt = -1.0\n", "'time.dt': must be >= 1e-12"),
    ("[time\n", "not valid TOML"),
])
def test_bad_scene_is_one_line(tmp_path, content, message):
    path = tmp_path / "s.toml"
    path.write_text(content)
    for cmd in ("check", "run"):
        assert message in one_line_error(bedload(cmd, str(path), "--out", str(tmp_path / "r"))
                                         if cmd == "run" else bedload(cmd, str(path)))


def test_missing_scene_file(tmp_path):
    assert "scene file not found" in one_line_error(bedload("check", str(tmp_path / "no.toml")))


def test_help_on_every_subcommand():
    for cmd in ("run", "check", "generate", "export", "demo"):
        proc = bedload(cmd, "--help")
        assert proc.returncode == 0 and "usage: bedload" in proc.stdout


def test_run_and_export_a_collision(tmp_path):
    out = tmp_path / "c"
    proc = bedload("run", "collision_pair.toml", "--out", str(out), "--export", "lammps",
                   "--export", "vtk")
    assert proc.returncode == 0, proc.stderr
    dump = (out / "frames.lammpstrj").read_text()
    assert dump.count("ITEM: TIMESTEP") == 101 and "ITEM: ATOMS id type x y z" in dump
    assert (out / "vtk" / "frames.vtk.series").is_file()
    again = bedload("run", "collision_pair.toml", "--out", str(out))
    assert "already holds results" in one_line_error(again)
    assert bedload("run", "collision_pair.toml", "--out", str(out),
                   "--overwrite").returncode == 0
