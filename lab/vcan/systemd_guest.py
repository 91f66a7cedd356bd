"""Boot the user-mode Linux guest of lab/vcan/uml_guest.py with a real systemd as PID 1, and udev, so that a unit
file runs as on the vehicle computer: Type=notify, the watchdog, Restart=, OnFailure=, BindsTo=/WantedBy= a
network device, the sandboxing (mount namespaces, seccomp, no capabilities).

The guest's root is the host's own file system, so the kernel mounts it read-only (``ro``) and an init script
makes every place systemd and the units write a guest-only one before it execs ``/lib/systemd/systemd``: tmpfs
on /run and /var; overlays with a tmpfs upper layer on /etc, /opt, /usr, /root and /tmp (what the guest writes
there vanishes with it); an empty tmpfs on /etc/systemd/system, so none of the host's enabled units start.
Results come back through a second, writable hostfs mount of one temporary directory (/run/guest). Into that
guest-only tree go the given files and symlinks (units in /etc/systemd/system/, as an administrator installs
them), the system users the units name, and — where the host has no udev — udev itself, unpacked from its
Debian package in apt's cache into the guest's /usr (``udev_package``). Units named in ``enable`` are enabled
(``systemctl enable``, offline: their [Install] section) before boot. systemd boots into
``guest-check.target``: sysinit.target (with udev), basic.target, whatever the enabled units' devices pull in,
and ``guest-check.service``, which runs the check script as root and powers the guest off
(``SuccessAction=poweroff-force``). sysinit.target's units that have nothing to do here are masked
(``MASKED``), and udev's coldplug is limited to network devices (the UML kernel has ~600 legacy pty devices:
16 s of rules for nothing).

Measured here (1 guest CPU, the host loaded by other work): systemd is exec'ed 4–10 s after the kernel starts
(the init script), reports "Startup finished" 8–19 s after it, and the check begins at 9–19 s; a bare
boot-check-poweroff takes ~25 s. Everything the units run is Python at the guest's speed: a start of the
controller (ExecStartPre= and ExecStart= to READY) took 20–58 s here.

systemd would take the guest for a Docker container ("Detected virtualization docker": the host's /.dockerenv,
which a read-only root cannot hide) and act as in one: PID 1 is started with ``container=`` set empty,
systemd's own way of telling PID 1 "no container" ("Detected virtualization uml"). Tools that ask from outside
PID 1, such as systemd-detect-virt, still answer "container-other".
"""

from __future__ import annotations

import grp
import io
import os
import pwd
import shlex
import shutil
import tarfile
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from lab.vcan.uml_guest import MODULE_ROOT, MODULES, _kernel_release, boot, guest_unavailable

SYSTEMD = Path("/lib/systemd/systemd")
UDEVD = Path("/lib/systemd/systemd-udevd")
APT_ARCHIVES = Path("/var/cache/apt/archives")
OVERLAY_MODULE = "fs/overlayfs/overlay.ko"
# guest-only overlays (upper layer on tmpfs) on the host's directories: /tmp too, not a bare tmpfs, since a
# checkout, its venv or the test's own temporary directory may lie under the host's /tmp
OVERLAID = ("/etc", "/opt", "/usr", "/root", "/tmp")
WRITABLE = (*OVERLAID, "/var", "/run", "/tmp")  # where ``files`` may go: the guest's own layers
# sysinit.target's units with nothing to do in this guest (a read-only host root, no disks, no network, no clock
# of its own), masked: each costs seconds on one slow CPU. systemd-remount-fs would remount the root by the
# host's fstab, systemd-timesyncd would try NTP servers.
MASKED = ("systemd-remount-fs.service", "systemd-timesyncd.service", "systemd-pstore.service",
          "systemd-random-seed.service", "systemd-sysusers.service", "systemd-firstboot.service",
          "systemd-machine-id-commit.service", "systemd-repart.service", "systemd-binfmt.service",
          "systemd-modules-load.service", "systemd-sysctl.service", "systemd-update-utmp.service",
          "systemd-journal-flush.service", "systemd-hwdb-update.service", "kmod-static-nodes.service",
          "ldconfig.service", "modprobe@configfs.service", "modprobe@dm_mod.service", "modprobe@fuse.service",
          "modprobe@loop.service", "modprobe@drm.service", "dev-hugepages.mount", "sys-kernel-debug.mount",
          "sys-kernel-tracing.mount", "sys-kernel-config.mount", "sys-fs-fuse-connections.mount",
          "proc-sys-fs-binfmt_misc.automount", "systemd-pcrphase.service", "systemd-pcrphase-sysinit.service",
          "systemd-tmpfiles-clean.timer")
UDEV_TRIGGER_DROP_IN = ("[Service]\nExecStart=\n"
                        "ExecStart=-udevadm trigger --type=devices --subsystem-match=net --action=add\n")
UDEV_MEMBERS = ("./bin/udevadm", "./lib/systemd/systemd-udevd", "./lib/systemd/system", "./lib/udev/rules.d",
                "./etc/udev")  # what the guest takes from the udev package
CHECK_UNIT = "guest-check.service"
TARGET = "guest-check.target"
FIRST_UID = 880  # the guest's system users: the first uid and gid from here that the host does not use


@dataclass(frozen=True)
class SystemdGuestResult:
    returncode: int  # the check script's exit status; 124: it ran past the timeout; 125: it never ran
    output: str  # the check script's stdout and stderr together
    journal: str  # the guest's journal (journalctl -b -o short-monotonic) after the check: the units' output
    boot_log: str  # the guest's console: the kernel, then systemd's own messages; then the init script's trace
    wall_s: float  # boot, check and power-off

    @property
    def ok(self) -> bool:
        return self.returncode == 0


def udev_package() -> Path | None:
    """Where the guest's udev comes from: None where the host has systemd-udevd installed (its own is used),
    else the newest ``udev_*.deb`` in apt's cache (``apt-get install --download-only udev`` puts one there)."""
    if UDEVD.exists():
        return None
    debs = sorted(APT_ARCHIVES.glob("udev_*.deb")) if APT_ARCHIVES.is_dir() else []
    return debs[-1] if debs else None


def systemd_guest_unavailable() -> str | None:
    """Why no systemd guest can be booted here (None: it can): no guest at all (``guest_unavailable``), no
    systemd, no overlay module for the guest kernel, no udev (installed, or its package in apt's cache)."""
    reason = guest_unavailable()
    if reason is not None:
        return reason
    if not SYSTEMD.exists() or shutil.which("systemctl") is None:
        return f"no {SYSTEMD} or systemctl (apt-get install systemd)"
    if not (MODULE_ROOT / _kernel_release() / "kernel" / OVERLAY_MODULE).exists():
        return f"no {OVERLAY_MODULE} for the guest kernel under {MODULE_ROOT}"
    if not UDEVD.exists():
        if udev_package() is None:
            return (f"no {UDEVD} and no udev package in {APT_ARCHIVES} (apt-get install udev, or only "
                    "apt-get install --download-only udev: the guest unpacks it into its own /usr)")
        if shutil.which("dpkg-deb") is None:
            return "no dpkg-deb to unpack the udev package with"
    return None


def untraversable_dirs(paths: Sequence[str | Path]) -> list[str]:
    """The directories above ``paths`` that others may not search (no o+x: /root, where an interpreter lies
    under /root/.pyenv): a service with a ``User=`` of its own cannot reach what is below — for ``traverse``."""
    found: list[str] = []
    for path in paths:
        for parent in Path(path).parents:
            try:
                if not parent.stat().st_mode & 0o001 and str(parent) not in found:
                    found.append(str(parent))
            except OSError:
                continue
    return found


def run_systemd_guest(check: str, *, files: Mapping[str, str | bytes] | None = None,
                      symlinks: Mapping[str, str] | None = None, enable: Sequence[str] = (),
                      users: Sequence[str] = (), traverse: Sequence[str] = (), links: Sequence[str] = (),
                      env: Mapping[str, str] | None = None, timeout_s: float = 300.0,
                      mem_mb: int = 1024) -> SystemdGuestResult:
    """Boot a guest with systemd as PID 1; run the shell script ``check`` as root once basic.target is reached;
    return its status and output, the journal and the console.

    ``files`` / ``symlinks``: guest paths (under /etc, /opt, /usr, /root, /var, /run or /tmp — the guest's own
    layers; anything else is refused) and their contents / targets; units go to /etc/systemd/system/.
    ``enable``: units to ``systemctl enable`` before boot (an instance such as ``name@vcan0.service`` works).
    ``users``: system users (each with its group) to add to the guest's /etc/passwd and /etc/group.
    ``traverse``: directories to make searchable by everyone in the guest (o+x on the overlay).
    ``links``: vcan links to create (down) before systemd starts — udev's coldplug announces them; the check
    may ``ip link add`` more. ``env``: the check's environment (default: this process's PATH, HOME,
    VIRTUAL_ENV, PYTHONPATH, LANG). 1–2 GiB of guest memory work (uml_guest.py)."""
    reason = systemd_guest_unavailable()
    if reason is not None:
        raise RuntimeError(f"no systemd guest here: {reason}")
    files, symlinks = dict(files or {}), dict(symlinks or {})
    for path in (*files, *symlinks):
        if not path.startswith("/") or ".." in Path(path).parts or not any(path.startswith(d + "/") for d in WRITABLE):
            raise ValueError(f"{path!r}: not in one of the guest's own layers {WRITABLE}")
        if path.startswith("/run/guest/"):
            raise ValueError(f"{path!r}: /run/guest is the results directory")
    for d in traverse:
        if not any(d == o or d.startswith(o + "/") for o in OVERLAID):
            raise ValueError(f"traverse {d!r}: not in one of the guest's overlays {OVERLAID}")
    env = dict(env) if env is not None else {k: v for k, v in os.environ.items()
                                             if k in ("PATH", "HOME", "VIRTUAL_ENV", "PYTHONPATH", "LANG")}
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="systemd-guest-") as work:
        work_dir = Path(work)
        own = {f"/etc/systemd/system/{name}": text for name, text in _units(timeout_s).items()}
        # /tmp is an overlay on the host's: its boot-time cleaning (tmpfiles.d's "D /tmp") would hide everything
        # there from the guest — a checkout, its venv, the test's files. Created, not cleaned
        own["/etc/tmpfiles.d/tmp.conf"] = "d /tmp 1777 root root -\n"
        masks = {f"/etc/systemd/system/{unit}": "/dev/null" for unit in MASKED}
        _write_tree(work_dir / "root.tar", {**own, **files}, {**masks, **symlinks})
        (work_dir / "check.sh").write_text(check if check.startswith("#!") else "#!/bin/sh\n" + check)
        (work_dir / "check-env").write_text("".join(f"{k}={shlex.quote(v)}\n" for k, v in env.items()))
        (work_dir / "check-wrapper").write_text(_check_wrapper(timeout_s))
        for name in ("check.sh", "check-wrapper"):
            (work_dir / name).chmod(0o755)
        script = work_dir / "init.sh"
        script.write_text(_init_script(work_dir, enable, users, traverse, links))
        script.chmod(0o755)
        boot_log = boot(script, mem_mb, Path(work), timeout_s + 120.0, root="ro")
        init_log = work_dir / "init.log"
        if init_log.exists():
            boot_log += "\n--- init.sh\n" + init_log.read_text(errors="replace")
        out, rc, journal = work_dir / "output.txt", work_dir / "returncode", work_dir / "journal.txt"
        return SystemdGuestResult(int(rc.read_text().strip() or 125) if rc.exists() else 125,
                                  out.read_text(errors="replace") if out.exists() else "",
                                  journal.read_text(errors="replace") if journal.exists() else "",
                                  boot_log, time.monotonic() - started)


def _write_tree(tar_path: Path, files: Mapping[str, str | bytes], symlinks: Mapping[str, str]) -> None:
    now = int(time.time())
    with tarfile.open(tar_path, "w") as tar:
        for path, content in files.items():
            data = content.encode() if isinstance(content, str) else content
            info = tarfile.TarInfo(path.lstrip("/"))
            info.size, info.mode, info.mtime = len(data), 0o644, now
            tar.addfile(info, io.BytesIO(data))
        for path, target in symlinks.items():
            info = tarfile.TarInfo(path.lstrip("/"))
            info.type, info.linkname, info.mtime = tarfile.SYMTYPE, target, now
            tar.addfile(info)


def _check_wrapper(timeout_s: float) -> str:
    return ("#!/bin/sh\nset -a; . /run/guest/check-env; set +a\ncd /\n"
            f"timeout {int(timeout_s)} /run/guest/check.sh > /run/guest/output.txt 2>&1\n"
            "echo $? > /run/guest/returncode\n"
            "journalctl -b --no-pager -o short-monotonic > /run/guest/journal.txt 2>&1\n"
            "sync\n")


def _units(timeout_s: float) -> dict[str, str]:
    return {
        TARGET: ("[Unit]\nDescription=The guest's check\nRequires=basic.target\nAfter=basic.target\n"
                 f"Wants={CHECK_UNIT}\n"),
        # Type=exec: started as soon as it runs, so the boot finishes; its end (success or not) powers off
        CHECK_UNIT: ("[Unit]\nDescription=The guest's check, then power-off\nAfter=basic.target\n"
                     "SuccessAction=poweroff-force\nFailureAction=poweroff-force\n"
                     "[Service]\nType=exec\nExecStart=/run/guest/check-wrapper\n"
                     f"RuntimeMaxSec={int(timeout_s) + 60}\n"),
        "systemd-udev-trigger.service.d/net-only.conf": UDEV_TRIGGER_DROP_IN,
    }


def _free_ids(count: int) -> list[int]:
    used = {p.pw_uid for p in pwd.getpwall()} | {g.gr_gid for g in grp.getgrall()}
    ids, n = [], FIRST_UID
    while len(ids) < count:
        if n not in used:
            ids.append(n)
        n += 1
    return ids


def _init_script(work: Path, enable: Sequence[str], users: Sequence[str], traverse: Sequence[str],
                 links: Sequence[str]) -> str:
    kernel = MODULE_ROOT / _kernel_release() / "kernel"
    q = shlex.quote
    lines = ["#!/bin/sh",
             "# PID 1 until it execs systemd. The root (the host's file system) is read-only: whatever is written",
             "# from here on lands in the guest's own tmpfs and overlays, or in /run/guest (the results directory).",
             "mount -t proc proc /proc", "mount -t sysfs sys /sys",
             "mount -t tmpfs -o mode=0755,nosuid,nodev tmpfs /run", "mkdir -p /run/guest",
             f"mount -t hostfs -o {q(str(work))} none /run/guest",
             "exec 3>&1 4>&2 > /run/guest/init.log 2>&1", "PS4='+ $(cut -d\\  -f1 /proc/uptime) '", "set -x",
             f"insmod {kernel / OVERLAY_MODULE}"]
    for d in OVERLAID:
        lines += [f"mkdir -p /run/overlay{d}/upper /run/overlay{d}/work",
                  f"mount -t overlay overlay -o lowerdir={d},upperdir=/run/overlay{d}/upper,"
                  f"workdir=/run/overlay{d}/work {d}"]
    lines += ["mount -t tmpfs -o mode=0755 tmpfs /etc/systemd/system  # none of the host's enabled units"]
    deb = udev_package()
    if deb is not None:  # before /var is the guest's: the package lies in the host's apt cache
        lines += [f"dpkg-deb --fsys-tarfile {q(str(deb))} | tar -x -C / --keep-directory-symlink --no-overwrite-dir "
                  + " ".join(UDEV_MEMBERS)]
    lines += ["chmod 1777 /tmp", "mount -t tmpfs -o mode=0755 tmpfs /var",
              "mkdir -p /var/tmp /var/log /var/lib /var/cache && chmod 1777 /var/tmp",
              "tar -x -C / --keep-directory-symlink --no-same-owner -f /run/guest/root.tar  # units, masks, files"]
    for user, uid in zip(users, _free_ids(len(users))):
        lines += [f"grep -q '^{user}:' /etc/passwd || "
                  f"{{ echo '{user}:x:{uid}:{uid}::/nonexistent:/usr/sbin/nologin' >> /etc/passwd; "
                  f"echo '{user}:x:{uid}:' >> /etc/group; }}"]
    lines += [f"chmod o+x {q(d)}" for d in traverse]
    lines += [f"insmod {kernel / m}" for m in MODULES]
    lines += [f"ip link add dev {q(link)} type vcan" for link in links]
    if enable:
        lines += ["systemctl enable " + " ".join(q(u) for u in enable)]
    lines += ["cat /proc/mounts",
              "export container=  # PID 1 is told: no container (else the host's /.dockerenv says Docker)",
              "exec 1>&3 2>&4 3>&- 4>&-",
              f"exec {SYSTEMD} --unit={TARGET} --log-target=console --log-level=info --show-status=no"]
    return "\n".join(lines) + "\n"
