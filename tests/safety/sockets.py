"""Listening sockets of a process tree, read from /proc: which of a run's processes
listen, on what address, and in which network namespace (each process's own
/proc/PID/net). A listener is exposed where the network can reach it: on an address other
than loopback (0.0.0.0, ::, an interface's) in a namespace that has an interface other
than loopback. One on 127.0.0.1 or ::1, or in a namespace whose only interface is `lo`,
is reachable from this machine only."""

from __future__ import annotations

import ipaddress
import os
import threading
import time
from pathlib import Path

LISTEN = "0A"  # TCP state code in /proc/net/tcp


def _address(hex_ip: str) -> ipaddress._BaseAddress:
    raw = bytes.fromhex(hex_ip)
    if len(raw) == 4:
        return ipaddress.IPv4Address(raw[::-1])
    # /proc/net/tcp6: four 32-bit words, each in host (little-endian) order
    words = b"".join(raw[k:k + 4][::-1] for k in range(0, 16, 4))
    address = ipaddress.IPv6Address(words)
    return address.ipv4_mapped or address


def listening(pid="self") -> dict[str, str]:
    """inode -> 'address:port' of every listening TCP socket in pid's network namespace."""
    found = {}
    for table in ("tcp", "tcp6"):
        try:
            rows = Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[3] == LISTEN:
                ip, port = fields[1].split(":")
                found[fields[9]] = f"{_address(ip)}:{int(port, 16)}"
    return found


def interfaces(pid="self") -> set[str]:
    """The network interfaces of pid's namespace."""
    try:
        rows = Path(f"/proc/{pid}/net/dev").read_text().splitlines()[2:]
    except OSError:
        return set()
    return {row.split(":")[0].strip() for row in rows if ":" in row}


def on_loopback(endpoint: str) -> bool:
    return ipaddress.ip_address(endpoint.rsplit(":", 1)[0]).is_loopback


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


def cmdline(pid: int) -> str:
    """A process's command line, its arguments joined by spaces ("" once it is gone)."""
    try:
        return (Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
                .decode(errors="replace"))
    except OSError:
        return ""


def _name(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return "?"


def listeners_of(pids) -> set[tuple[str, str, bool]]:
    """(process name, address:port, exposed) of each listening socket that pids hold."""
    held = set()
    for pid in pids:
        try:
            links = [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
            sockets = listening(pid)
            shut_in = interfaces(pid) <= {"lo"}
        except OSError:
            continue
        for link in links:
            if link.startswith("socket:[") and link[8:-1] in sockets:
                where = sockets[link[8:-1]]
                held.add((_name(pid), where, not (shut_in or on_loopback(where))))
    return held


def exposed(seen) -> set:
    return {s for s in seen if s[2]}


def watch(work, interval: float = 0.02):
    """Run work() in a thread while polling the listeners of this process's children;
    returns (work's result, listeners seen, number of polls that saw a child)."""
    outcome = {}

    def target():
        try:
            outcome["result"] = work()
        except BaseException as exc:  # re-raised below, in the caller's thread
            outcome["error"] = exc

    runner = threading.Thread(target=target)
    runner.start()
    seen, polls = set(), 0
    while runner.is_alive():
        children = descendants(os.getpid())
        if children:
            polls += 1
            seen |= listeners_of(children)
        time.sleep(interval)
    runner.join()
    if "error" in outcome:
        raise outcome["error"]
    return outcome.get("result"), seen, polls
