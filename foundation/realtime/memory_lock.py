"""Keep the controller's memory in RAM: ``mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT)``.

A page swapped out under memory pressure costs the control loop a disk read when it next touches it —
tens of milliseconds, far past a 10 ms period. Locking keeps every page the process has touched, and every
page it touches later, resident. ``MCL_ONFAULT`` (Linux 4.4) locks pages as they are first touched rather
than loading every mapping now: the interpreter maps hundreds of MB of libraries (torch, CasADi) it never
reads, which a plain MCL_CURRENT would make resident. Python's standard library has no mlockall; this is
the libc call through ctypes. Needs RLIMIT_MEMLOCK (the unit's ``LimitMEMLOCK=infinity``) or CAP_IPC_LOCK.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import resource

MCL_CURRENT, MCL_FUTURE, MCL_ONFAULT = 1, 2, 4  # <sys/mman.h> on Linux


class MemoryLockRefused(OSError):
    """mlockall failed; the message names the limit to raise."""


def lock_process_memory() -> str:
    """Lock the process's memory (see the module docstring); returns the flags used, as words. Raises
    MemoryLockRefused naming RLIMIT_MEMLOCK when the kernel refuses."""
    if not os.uname().sysname == "Linux":
        raise MemoryLockRefused("[realtime] lock_memory: mlockall is Linux only")
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    flags = MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT
    if libc.mlockall(flags) != 0:
        err = ctypes.get_errno()
        soft, _ = resource.getrlimit(resource.RLIMIT_MEMLOCK)
        limit = "unlimited" if soft == resource.RLIM_INFINITY else f"{soft} bytes"
        raise MemoryLockRefused(f"[realtime] lock_memory = true: mlockall refused ({os.strerror(err)}); "
                                f"RLIMIT_MEMLOCK is {limit} (the unit's LimitMEMLOCK=infinity, or CAP_IPC_LOCK)")
    return "MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT"


def locked_bytes() -> int | None:
    """VmLck of this process from /proc (bytes), None where it cannot be read."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmLck:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None
