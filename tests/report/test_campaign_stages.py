"""The campaign's stages leave what is on disk usable: a stage's output file is replaced
only by a command that succeeded, and an extreme case an engine failed names a log that
is kept."""

from __future__ import annotations

from bedload.data import scene_path
from bedload.campaign.stages import _forced, bedload_command
from bedload.scene import load_scene
from support.engines import need


def test_a_failed_command_leaves_the_earlier_output(tmp_path):
    out, log = tmp_path / "bench.json", tmp_path / "logs" / "bench.log"
    out.write_text("[]")
    assert bedload_command(["bench", "--case"], log, stdout=out) != 0  # argparse refuses
    assert out.read_text() == "[]" and "--case" in log.read_text()
    assert not list(tmp_path.glob("*.part"))
    assert bedload_command(["keys", "fluid"], log, stdout=out) == 0
    assert "fluid.shields" in out.read_text()
    assert not list(tmp_path.glob("*.part"))


def test_an_engine_failure_names_a_log_that_is_kept(tmp_path):
    """LIGGGHTS at the paper's dt = 2e-5 s on the paper bed: the run fails within its
    packing, and the reason names the engine's log where it is kept."""
    need("liggghts")
    scene = load_scene(scene_path("paper_table1_dt")).replace(**{"time.duration": 0.01})
    kept = tmp_path / "logs" / "stability-dt-liggghts.log"
    observed, reason = _forced(scene, "liggghts", tmp_path / "run" / "liggghts", kept)
    assert observed == "blew-up"
    assert kept.exists() and str(kept) in reason and kept.read_bytes().strip()
