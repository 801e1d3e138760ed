"""The lock a running study holds on its folder: a second `robmot study` started into the same
folder is refused (both would run every run).

    lock(out_dir)            # the driver, after claiming the folder
    release_lock_in_child()  # a forked worker closes its copy of the descriptor
    unlock()                 # the driver, when the start ends (the kernel drops it at exit too)
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

from sim.base.errors import UserError

LOCK_FILE = ".robmot-study.lock"
_LOCK_FD: int | None = None


def lock(out_dir: Path) -> None:
    """Hold an exclusive lock on DIR for this start: a second study started into the same
    folder is refused (both would run every run). The kernel drops it when we exit."""
    global _LOCK_FD
    path = out_dir / LOCK_FILE
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.read(fd, 32).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise UserError(f"{out_dir}: another `robmot study` (pid {holder}) is running into "
                        "this folder; wait for it to finish or choose another --out") from None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _LOCK_FD = fd


def unlock() -> None:
    global _LOCK_FD
    if _LOCK_FD is not None:
        os.close(_LOCK_FD)
        _LOCK_FD = None


def release_lock_in_child() -> None:
    """A forked worker closes its copy of the lock's descriptor (the driver keeps it)."""
    unlock()
