"""Run a command inside a user-mode Linux guest whose kernel has SocketCAN, with ``vcan0`` up.

The kernels of some hosts (containers, CI machines) have no CAN: ``socket(AF_CAN, ...)`` fails. Debian's
``user-mode-linux`` package runs a Linux 6.1 kernel as an ordinary process, with CAN, CAN_RAW and vcan as
modules and HOSTFS built in, so the guest's root is the host's own file system: the guest runs the host's
venv, reads the checkout, and writes its results where the host reads them. ``run_in_guest`` boots it with
an init script that mounts /proc and /sys, loads ``can``, ``can-raw``, ``can-dev`` and ``vcan`` with
``insmod`` (Debian ``kmod``), brings ``vcan0`` (and any more names in ``links``) up with ``ip``, runs the
command in ``cwd`` with ``env``, writes its exit status and output beside the script, and powers the guest
off (``echo o > /proc/sysrq-trigger``). Boot to command takes ~3 s here.

Inside the guest pure Python runs at the host's speed, but memory-heavy work is 10–25× slower (a 2000 ×
2000 matmul 2.9 s against 0.2 s): keep what runs there light. A host whose own kernel has vcan needs none
of this (``host_has_vcan``): the same tests run there directly.
"""

from __future__ import annotations

import os
import platform
import shlex
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

UML = "linux.uml"
MODULES = ("net/can/can.ko", "net/can/can-raw.ko", "drivers/net/can/dev/can-dev.ko", "drivers/net/can/vcan.ko")
MODULE_ROOT = Path("/usr/lib/uml/modules")
DEBIAN_PACKAGES = ("user-mode-linux", "kmod", "iproute2", "can-utils")


@dataclass(frozen=True)
class GuestResult:
    returncode: int  # the command's exit status; 124: it ran past the timeout; 125: the guest did not run it
    output: str  # the command's stdout and stderr together
    boot_log: str  # the guest kernel's console (for a guest that did not come up)
    wall_s: float  # boot, command and power-off

    @property
    def ok(self) -> bool:
        return self.returncode == 0


def host_has_vcan(link: str = "vcan0") -> bool:
    """Whether this host's own kernel speaks SocketCAN and has ``link`` (then no guest is needed)."""
    if not hasattr(socket, "AF_CAN"):
        return False
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError:
        return False
    return Path("/sys/class/net", link).exists()


def guest_unavailable() -> str | None:
    """Why no guest can be booted here (None: it can): no linux.uml, no modules for its kernel, no ip."""
    if platform.system() != "Linux":
        return f"user-mode Linux needs a Linux host, not {platform.system()}"
    if shutil.which(UML) is None:
        return f"no {UML} (apt-get install {' '.join(DEBIAN_PACKAGES)})"
    if shutil.which("insmod") is None or shutil.which("ip") is None:
        return "no insmod or ip (apt-get install kmod iproute2)"
    if not MODULE_ROOT.is_dir() or not any(MODULE_ROOT.iterdir()):
        return f"no guest kernel modules under {MODULE_ROOT} (the user-mode-linux package ships them)"
    return None


def boot(init: Path, mem_mb: int, cwd: Path, timeout_s: float, root: str = "rw") -> str:
    """Boot the guest with ``init`` as its first process, the host's file system as its root (``root``: "rw" or
    "ro"), and wait for it to power off (killed after ``timeout_s``); its console output."""
    argv = [UML, f"mem={mem_mb}M", "rootfstype=hostfs", "rootflags=/", root, f"init={init}", "con=null",
            "con0=fd:0,fd:1"]
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            cwd=cwd, start_new_session=True)
    try:
        console, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        console, _ = proc.communicate()
    return console.decode("utf-8", errors="replace")


def run_in_guest(command: Sequence[str] | str, cwd: str | Path, env: Mapping[str, str] | None = None,
                 timeout_s: float = 600.0, mem_mb: int = 1024, links: Sequence[str] = ("vcan0",)) -> GuestResult:
    """Boot a guest, run ``command`` (argv, or one shell line) in ``cwd`` with ``env`` (default: this
    process's PATH, HOME, TMPDIR, VIRTUAL_ENV, PYTHONPATH), return its status and output. 3 GiB of guest
    memory aborted on these machines; 1–2 GiB work."""
    reason = guest_unavailable()
    if reason is not None:
        raise RuntimeError(f"no user-mode Linux guest here: {reason}")
    kernel_release = _kernel_release()
    shell_line = command if isinstance(command, str) else shlex.join(command)
    env = dict(env) if env is not None else {k: v for k, v in os.environ.items()
                                             if k in ("PATH", "HOME", "TMPDIR", "VIRTUAL_ENV", "PYTHONPATH", "LANG")}
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="uml-guest-") as work:
        work_dir = Path(work)
        out, rc = work_dir / "output.txt", work_dir / "returncode"
        script = work_dir / "init.sh"
        script.write_text(_init_script(kernel_release, links, env, Path(cwd).resolve(), shell_line, out, rc, timeout_s))
        script.chmod(0o755)
        boot_log = boot(script, mem_mb, work_dir, timeout_s + 60.0)
        output = out.read_text(errors="replace") if out.exists() else ""
        code = int(rc.read_text().strip() or 125) if rc.exists() else 125
    return GuestResult(code, output, boot_log, time.monotonic() - started)


def _kernel_release() -> str:
    releases = sorted(p.name for p in MODULE_ROOT.iterdir() if p.is_dir())
    return releases[-1]


def _init_script(release: str, links: Sequence[str], env: Mapping[str, str], cwd: Path, command: str, out: Path,
                 rc: Path, timeout_s: float) -> str:
    root = MODULE_ROOT / release / "kernel"
    lines = ["#!/bin/sh", "mount -t proc proc /proc", "mount -t sysfs sys /sys",
             "mount -t tmpfs shm /dev/shm 2>/dev/null"]
    lines += [f"insmod {root / m} || echo 'insmod {m} failed' >> {out}" for m in MODULES]
    for link in links:
        lines += [f"ip link add dev {shlex.quote(link)} type vcan", f"ip link set up {shlex.quote(link)}"]
    lines += [f"export {k}={shlex.quote(v)}" for k, v in env.items()]
    lines += [f"cd {shlex.quote(str(cwd))}",
              f"timeout {int(timeout_s)} sh -c {shlex.quote(command)} >> {out} 2>&1",
              f"echo $? > {rc}", "sync", "echo o > /proc/sysrq-trigger", "sleep 10"]
    return "\n".join(lines) + "\n"
