"""Bringing the CAN link up as the configuration says (``[can] channel``, ``bitrate``, ``restart_ms``), so
the unit's ExecStartPre holds no bitrate or interface name of its own.

A SocketCAN link takes its bitrate only while down: the commands are ``ip link set CH down`` (allowed to
fail: the link may already be down), ``ip link set CH type can bitrate B restart-ms R``, ``ip link set
CH up``. A virtual CAN link (vcan) has no bitrate: it is only brought up. Other interfaces (udp_multicast,
virtual) have no link to configure.
"""

from __future__ import annotations

import json
import subprocess

IP = "/usr/sbin/ip"


def link_kind(channel: str) -> str | None:
    """The link's kind as the kernel reports it (``ip -json -details link show``: "can", "vcan", …), None
    when there is no such link."""
    result = subprocess.run([IP, "-json", "-details", "link", "show", channel], capture_output=True, text=True)
    if result.returncode != 0:
        return None
    links = json.loads(result.stdout or "[]")
    return (links[0].get("linkinfo") or {}).get("info_kind") if links else None


def setup_commands(channel: str, bitrate: int, restart_ms: int, kind: str) -> list[tuple[list[str], bool]]:
    """(argv, may fail) of each command that brings ``channel`` up."""
    if kind == "vcan":
        return [([IP, "link", "set", channel, "up"], False)]
    link = [IP, "link", "set", channel, "type", "can", "bitrate", str(bitrate)]
    if restart_ms:
        link += ["restart-ms", str(restart_ms)]
    return [([IP, "link", "set", channel, "down"], True), (link, False), ([IP, "link", "set", channel, "up"], False)]


def bring_up(channel: str, bitrate: int, restart_ms: int, kind: str) -> list[str]:
    """Run the commands; the words of what was done. OSError naming the command that failed."""
    done = []
    for argv, may_fail in setup_commands(channel, bitrate, restart_ms, kind):
        result = subprocess.run(argv, capture_output=True, text=True)
        if result.returncode != 0 and not may_fail:
            raise OSError(f"`{' '.join(argv)}` failed: {result.stderr.strip() or result.returncode}")
        done.append(" ".join(argv))
    return done


def check_unit_channel(configured: str, instance: str | None, config: str) -> None:
    """The unit ``offroad-pilot@CHANNEL`` is bound to its instance's network device; the controller must open
    that link. ValueError naming both where the configuration's ``[can] channel`` is another (None: no
    instance given, nothing to check)."""
    if instance is not None and instance != configured:
        raise ValueError(f"the unit is for CAN link {instance!r} (offroad-pilot@{instance}) but {config} says "
                         f"[can] channel = {configured!r}: enable offroad-pilot@{configured}, or change the channel")
