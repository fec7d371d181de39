"""No engine run opens a network listener (docs/engines.md). The `yade` launcher opens a
Python prompt and an XMLRPC server on all interfaces; bedload runs the generated script
with Debian's python3 importing yade as a library instead. While a YADE run goes on, the
listening TCP sockets of every process it started are polled from /proc."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import bedload
from helpers import need, small_bed

pytestmark = pytest.mark.engine

LISTEN = "0A"  # TCP state code in /proc/net/tcp


def listening_inodes() -> set[str]:
    inodes = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[3] == LISTEN:
                inodes.add(fields[9])
    return inodes


def descendants(pid: int) -> set[int]:
    """Processes below pid, from each process's parent in /proc/<pid>/stat."""
    parent = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parent[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parent.items() if pp in frontier} - found
        found |= frontier
    return found


def listeners_of(pids) -> set[int]:
    """Those of pids that hold a listening TCP socket."""
    listening = listening_inodes()
    holders = set()
    for pid in pids:
        try:
            links = [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
        except OSError:
            continue
        if any(link.startswith("socket:[") and link[8:-1] in listening for link in links):
            holders.add(pid)
    return holders


def test_the_probe_sees_a_listener():
    """The check below can fail: a child that listens on localhost is found."""
    code = ("import socket, time; s = socket.socket(); s.bind(('127.0.0.1', 0)); s.listen();"
            "print('up', flush=True); time.sleep(30)")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "up"
        assert child.pid in listeners_of(descendants(os.getpid()))
    finally:
        child.kill()
        child.wait()


def test_yade_run_opens_no_listener(tmp_path):
    need("yade")
    scene = small_bed(**{"time.packing": 0.02, "time.duration": 0.004})
    outcome = {}

    def work():
        try:
            outcome["result"] = bedload.run(scene, engine="yade", out=tmp_path / "run")
        except BaseException as exc:  # reported below, in the test's thread
            outcome["error"] = exc

    runner = threading.Thread(target=work)
    runner.start()
    seen, polls = set(), 0
    while runner.is_alive():
        children = descendants(os.getpid())
        if children:
            polls += 1
            seen |= listeners_of(children)
        time.sleep(0.02)
    runner.join()
    if "error" in outcome:
        raise outcome["error"]
    assert polls >= 10, "the run ended before it could be watched"
    assert not seen, f"processes {seen} listened on a TCP socket"
