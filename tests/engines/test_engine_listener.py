"""No engine run opens a network listener (docs/engines.md). The `yade` launcher opens a
Python prompt and an XMLRPC server on all interfaces; bedload runs the generated script
with Debian's python3 importing yade as a library instead. While a YADE run goes on, the
listening TCP sockets of every process it started are polled from /proc."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

import bedload
from support.engines import need
from support.scenes import small_bed
from safety.sockets import descendants, listeners_of, watch

pytestmark = pytest.mark.engine


def test_the_probe_sees_a_listener():
    """The check below can fail: a child that listens on localhost is found."""
    code = ("import socket, time; s = socket.socket(); s.bind(('127.0.0.1', 0)); s.listen();"
            "print('up', flush=True); time.sleep(30)")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "up"
        held = listeners_of(descendants(os.getpid()))
        assert any(where.startswith("127.0.0.1:") and not out for _, where, out in held)
    finally:
        child.kill()
        child.wait()


def test_yade_run_opens_no_listener(tmp_path):
    need("yade")
    scene = small_bed(**{"time.packing": 0.02, "time.duration": 0.004})
    _, seen, polls = watch(lambda: bedload.run(scene, engine="yade", out=tmp_path / "run"))
    assert polls >= 10, "the run ended before it could be watched"
    assert not seen, f"processes {seen} listened on a TCP socket"
