"""One writer to an output folder at a time: an exclusive, non-blocking ``flock`` on a lock file in it, released
when the file is closed and by the kernel when the process dies (so a killed run never leaves a stale lock)."""
from __future__ import annotations

import fcntl
from pathlib import Path

from planner import ScenarioError


def locked(folder: Path, name: str, holder: str):
    """``folder/name`` open and holding the lock; ScenarioError (exit 2) naming ``holder`` (who else writes
    there, as the user knows it) when another process holds it."""
    lock = open(folder / name, "a+")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise ScenarioError(folder, "output", str(folder), f"is being written by another {holder} (wait for it to "
                            "finish, or choose another -o folder)") from None
    return lock
