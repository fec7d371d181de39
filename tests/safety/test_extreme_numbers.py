"""Numbers at the edge of a double or an integer, and names that hold terminal escapes:
each is refused in one line naming the key, before anything is allocated, and a NaN that
arises anyway is a blow-up, not a finished run."""

from __future__ import annotations

import resource

import numpy as np
import pytest

import bedload
from bedload.errors import BlowUpError
from bedload.native.run import NativeModel
from support.scenes import explicit_scene
from safety.hostile import bedload as cli, no_escape, one_line_error

PAIR = [dict(x=0.01, y=0.01, vx=0.1), dict(x=0.02, y=0.01)]

# (scene text, the key the refusal names, the commands that failed on it)
EXTREMES = {
    "dt of the smallest double": ("[time]\ndt = 5e-324\n", "'time.dt'",
                                  ("check", "generate", "run")),
    "duration 1e300": ("[time]\nduration = 1e300\n", "'time.duration'", ("generate", "run")),
    "diameter 1e-300": ("[particles]\ndiameter = 1e-300\n", "'particles.diameter'",
                        ("check", "run")),
    "density 1e308": ("[particles]\ndensity = 1e308\n", "'particles.density'", ("run",)),
    "a body at x = 1e300": ("[fluid]\nenabled = false\n[turbulence]\nenabled = false\n"
                            "[[body]]\nx = 1e300\ny = 0.01\n", "'body[0].x'", ("run",)),
    "a body at vx = 1e300": ("[fluid]\nenabled = false\n[turbulence]\nenabled = false\n"
                             "[[body]]\nx = 0.0\ny = 0.01\nvx = 1e300\n", "'body[0].vx'",
                             ("check", "run")),
    "10^6 x 10^6 grains": ("[bed]\ncolumns = 1000000\nlayers = 1000000\n", "'bed.",
                           ("check", "run")),
    "int64-max grains": ("[bed]\ncolumns = 9223372036854775807\n", "'bed.columns'",
                         ("check",)),
    "9e6 grains, within the key ranges": ("[bed]\ncolumns = 3000\nlayers = 3000\n",
                                          "'bed.columns' x 'bed.layers'", ("check", "run")),
    "a seed past LIGGGHTS' 10^6": ("[run]\nseed = 1000001\n", "'run.seed'",
                                   ("generate", "run")),
    "a seed past 2^64": ("[run]\nseed = 18446744073709551617\n", "'run.seed'", ("run",)),
    "a frame every dt for ages": ("[time]\ndt = 1e-12\nduration = 1e3\n[output]\n"
                                  "every = 1e-12\n", "'time.dt'", ("check", "generate")),
}
CASES = [(name, command) for name, (_, _, commands) in EXTREMES.items() for command in commands]


def _limited_memory():
    """The command may map 1 GiB at most: a scene that allocates before it is checked
    ends in MemoryError (old code: 1.2 GB for a 9e6-grain check)."""
    resource.setrlimit(resource.RLIMIT_AS, (2**30, 2**30))


@pytest.mark.parametrize("name, command", CASES)
def test_an_extreme_number_is_refused_in_one_line(tmp_path, name, command):
    """On the old code: `time.dt = 5e-324` was called stable by `check`, and `run --force`
    and `generate` overflowed; duration 1e300, diameter 1e-300 and vx 1e300 gave
    tracebacks; density 1e308 finished with every energy NaN; x = 1e300 came back as
    x_unwrapped = -4.6e17; 10^12 grains ended in MemoryError; a seed wrapped silently
    (mod 10^6 in LIGGGHTS, mod 2^64 in the turbulence)."""
    text, key, _ = EXTREMES[name]
    scene = tmp_path / "s.toml"
    scene.write_text(text)
    args = {"check": [], "generate": ["--engine", "liggghts", "--out", tmp_path / "deck"],
            "run": ["--out", tmp_path / "run", "--force"]}[command]
    done = cli(command, scene, *args, preexec_fn=_limited_memory, timeout=120)
    line = one_line_error(done)
    assert key in line, line
    assert not (tmp_path / "run").exists() and not (tmp_path / "deck").exists()


def test_a_key_name_with_terminal_escapes_is_printed_quoted(tmp_path):
    """A key named `\\u001b[2J` (clear the screen) was printed raw by `check`."""
    scene = tmp_path / "s.toml"
    scene.write_text('[time]\n"\\u001b[2Jdt" = 1.0\n')
    line = one_line_error(cli("check", scene))
    assert no_escape(line) and "\\x1b[2J" in line, repr(line)
    scene.write_text('["\\u001b]0;pwned\\u0007"]\nx = 1\n')
    line = one_line_error(cli("check", scene))
    assert no_escape(line) and "\\x1b]0;pwned\\x07" in line, repr(line)


def test_a_nan_anywhere_in_the_state_is_a_blow_up(tmp_path, monkeypatch):
    """A NaN in a force or an energy (density 1e308 made every energy NaN) finished as a
    run: the kernel checks positions and velocities only. Here one grain's fluid force
    turns NaN after the first frame; the run must stop as blown-up."""
    real = NativeModel.advance

    def poisoned(self, *args):
        out = real(self, *args)
        self.grains.fdx[1] = np.nan
        return out

    monkeypatch.setattr(NativeModel, "advance", poisoned)
    scene = explicit_scene(PAIR)
    with pytest.raises(BlowUpError, match="particle 1 shows a non-finite"):
        bedload.run(scene, out=tmp_path / "run")
    assert bedload.open_result(tmp_path / "run").meta["status"] == "blown-up"
