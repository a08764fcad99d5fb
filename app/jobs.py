"""Background jobs are forked copies of the server process: which pid is one, still at work."""
from __future__ import annotations

import psutil

__all__ = ["server_copy"]


def server_copy(pid) -> psutil.Process | None:
    """The process `pid` if it is alive (not a zombie) and runs this server's command line (a
    forked job, or a worker of the same server), else None (gone, or a reused pid)."""
    try:
        proc = psutil.Process(int(pid))
        if proc.status() == psutil.STATUS_ZOMBIE or proc.cmdline() != psutil.Process().cmdline():
            return None
        return proc
    except (psutil.Error, TypeError, ValueError, OverflowError):
        return None
