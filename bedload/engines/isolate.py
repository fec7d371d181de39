"""Start an engine with no network: `python3 -I isolate.py PROGRAM ARGS...` moves itself
into a network namespace of its own, in which only the loopback interface exists, brings
that up and execs PROGRAM. Whatever the engine or its MPI runtime listens on (OpenMPI's
out-of-band channel binds every interface, whatever its settings say) is reachable from
this namespace only, and the engine reaches nothing outside it.

It imports nothing of bedload (it runs before the engine, in the engine's process) and
only the standard library. Exit status 126 with one line on stderr where the system
refuses a namespace (the runner then says so).
"""

import ctypes
import fcntl
import os
import socket
import struct
import sys

CLONE_NEWUSER = 0x10000000
CLONE_NEWNET = 0x40000000
SIOCGIFFLAGS, SIOCSIFFLAGS = 0x8913, 0x8914
IFF_UP = 0x1
REFUSED = 126


def _unshare(flags: int):
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.unshare(flags) != 0:
        raise OSError(ctypes.get_errno(), os.strerror(ctypes.get_errno()))


def _map_self(uid: int, gid: int):
    """In a new user namespace: be the same user and group as before."""
    with open("/proc/self/setgroups", "w") as fh:
        fh.write("deny")
    with open("/proc/self/uid_map", "w") as fh:
        fh.write(f"{uid} {uid} 1")
    with open("/proc/self/gid_map", "w") as fh:
        fh.write(f"{gid} {gid} 1")


def _loopback_up():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        request = struct.pack("16sH14x", b"lo", 0)
        flags = struct.unpack("16sH14x", fcntl.ioctl(s, SIOCGIFFLAGS, request))[1]
        fcntl.ioctl(s, SIOCSIFFLAGS, struct.pack("16sH14x", b"lo", flags | IFF_UP))


def main(argv):
    uid, gid = os.geteuid(), os.getegid()
    try:
        if uid == 0:
            _unshare(CLONE_NEWNET)
        else:  # a user namespace gives the right to make a network namespace
            _unshare(CLONE_NEWUSER | CLONE_NEWNET)
            _map_self(uid, gid)
        _loopback_up()
    except OSError as exc:
        print(f"bedload-isolate: no network namespace: {exc.strerror or exc}", file=sys.stderr)
        return REFUSED
    os.execv(argv[0], argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
