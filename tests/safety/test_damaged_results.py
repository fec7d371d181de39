"""Damaged or crafted files in a run directory: a checkpoint with indices out of range
(it crashed the kernel), arrays of the wrong length, truncated or random files, a
meta.json that is not an object, a chunk under a name a run never writes. Each is one
line naming the file and what is wrong with it, a non-zero exit, and the run directory
left as it was."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import bedload
from support.scenes import shipped, small_bed
from safety.hostile import bedload as cli, one_line_error

# more than FLUSH_FRAMES frames: the run writes checkpoints as it goes
CHECKPOINTED = {"output.every": 1e-7, "time.duration": 4e-5}


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    """A native run with checkpoints, marked interrupted as a Ctrl-C leaves it."""
    out = tmp_path_factory.mktemp("stopped") / "run"
    bedload.run(shipped("collision_pair").replace(**CHECKPOINTED), out=out)
    meta = json.loads((out / "meta.json").read_text())
    (out / "meta.json").write_text(json.dumps(dict(meta, status="interrupted")))
    assert (out / "checkpoint.npz").is_file()
    return out


def _copy(src, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(src, out)
    return out


def _craft(out, **changes):
    with np.load(out / "checkpoint.npz") as z:
        saved = {k: z[k] for k in z.files}
    for k, v in changes.items():
        saved[k] = v(saved[k]) if callable(v) else v
    np.savez(out / "checkpoint.npz", **saved)


def _unchanged(out, before):
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before, "the refused resume changed the run directory"


def _snapshot(out):
    return {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}


def test_an_untouched_checkpoint_resumes(stopped, tmp_path):
    """The control: the resume the crafted checkpoints below are refused is possible."""
    out = _copy(stopped, tmp_path)
    done = cli("run", "--resume", out)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "meta.json").read_text())["status"] == "finished"


CRAFTED = {
    "pair index far out of range": dict(pair_i=lambda a: np.full_like(a, 50_000_000)),
    "pair indices i >= j": dict(pair_j=lambda a: np.zeros_like(a)),
    "pair array of another length": dict(pair_e_n=lambda a: np.zeros(a.size + 3)),
    "grain array of another length": dict(grain_x=lambda a: a[:-1]),
    "a NaN position": dict(grain_y=lambda a: np.where(np.arange(a.size) == 0, np.nan, a)),
    "an integer where floats belong": dict(grain_vx=lambda a: a.astype(np.int64)),
    "stage past the scene's": dict(stage=np.array(7)),
    "a chunk count past the chunks": dict(count_frames=np.array(10**6)),
}


@pytest.mark.parametrize("name", CRAFTED)
def test_a_crafted_checkpoint_is_refused_in_one_line(stopped, tmp_path, name):
    """`pair_i[:] = 50_000_000` in checkpoint.npz, then --resume: a segmentation fault
    (exit 139); arrays of the wrong length gave a traceback."""
    out = _copy(stopped, tmp_path)
    _craft(out, **CRAFTED[name])
    before = _snapshot(out)
    line = one_line_error(cli("run", "--resume", out))
    assert "checkpoint.npz" in line
    _unchanged(out, before)


def test_a_truncated_checkpoint_is_refused_in_one_line(stopped, tmp_path):
    """A checkpoint cut short (a copy interrupted): a traceback from the zip reader."""
    out = _copy(stopped, tmp_path)
    data = (out / "checkpoint.npz").read_bytes()
    (out / "checkpoint.npz").write_bytes(data[:len(data) // 2])
    line = one_line_error(cli("run", "--resume", out))
    assert "checkpoint.npz is damaged" in line


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished run of a small sheared bed (something to analyse)."""
    out = tmp_path_factory.mktemp("finished") / "run"
    bedload.run(small_bed(**{"output.contacts": False}), out=out)
    return out


def _meta(text):
    return lambda out: (out / "meta.json").write_bytes(text)


def _chunk(stream, name, data=None, cut=None):
    def damage(out):
        first = out / stream / "000000.npz"
        raw = first.read_bytes()
        if cut is not None:
            raw = raw[:int(len(raw) * cut)]
        (out / stream / name).write_bytes(raw if data is None else data)
    return damage


def _drop_column(out):
    path = out / "frames" / "000000.npz"
    with np.load(path) as z:
        saved = {k: z[k] for k in z.files if k != "vx"}
    np.savez(path, **saved)


DAMAGE = {
    "meta.json holds a list": (_meta(b"[1, 2]"), "meta.json is damaged: not a JSON object"),
    "meta.json not UTF-8": (_meta(b'{"engine": "\xff\xfe"}'), "meta.json is damaged (not UTF-8"),
    "meta.json y_origin a word": (
        lambda out: (out / "meta.json").write_text(json.dumps(dict(
            json.loads((out / "meta.json").read_text()), y_origin="abc"))),
        "'y_origin' is 'abc'"),
    "truncated chunk": (_chunk("frames", "000000.npz", cut=0.5), "000000.npz is damaged"),
    "random bytes for a chunk": (_chunk("frames", "000000.npz", data=bytes(range(256)) * 9),
                                 "000000.npz is damaged"),
    "a column missing": (_drop_column, "000000.npz is damaged: no column vx"),
    "a chunk named 0x1.npz": (_chunk("frames", "0x1.npz"), "0x1.npz is not a chunk"),
    "a stray frames/1abc.npz": (_chunk("frames", "1abc.npz"), "1abc.npz is not a chunk"),
    "a chunk missing in the numbering": (_chunk("frames", "000002.npz"),
                                         "chunk 2 where chunk 1 should be"),
}


@pytest.mark.parametrize("name", DAMAGE)
@pytest.mark.parametrize("command", ["export", "analyze"])
def test_a_damaged_run_directory_is_one_line_naming_the_file(finished, tmp_path, name,
                                                              command):
    """Each of these gave a traceback, or (a stray frames/1abc.npz, read as a chunk)
    frames twice over and exit 0."""
    out = _copy(finished, tmp_path)
    damage, expected = DAMAGE[name]
    damage(out)
    args = ["--format", "lammps"] if command == "export" else ["--no-figures"]
    line = one_line_error(cli(command, out, *args))
    assert expected in line, line
    assert not (out / "frames.lammpstrj").exists() and not (out / "analysis").exists()


def test_analyze_of_a_run_without_a_flow_is_one_line(stopped, tmp_path):
    """`analyze` of a collision_pair run (no fluid) died on a NaN in choose_batches."""
    out = _copy(stopped, tmp_path)
    line = one_line_error(cli("analyze", out, "--no-figures"))
    assert "without a sheared flow" in line
