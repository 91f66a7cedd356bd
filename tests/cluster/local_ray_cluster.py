"""A Ray cluster of two nodes on the loopback address, started with `ray start` and ended with it."""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_command() -> list[str]:
    """`ray` of this interpreter's environment."""
    return [str(Path(sys.executable).with_name("ray"))]


@contextmanager
def two_node_cluster(cpus_per_node: int = 1):
    """Yield (the head's address "127.0.0.1:PORT", the environment a driver needs to join) of a head and
    a second node, each `ray start --block` in a process of its own (a short --temp-dir: Ray's socket paths
    must fit 107 bytes). The nodes and their drivers share a fresh token (RAY_AUTH_MODE=token). Each node
    is ended by SIGTERM to its own process, which stops that node's daemons — not `ray stop`, which stops
    every Ray instance of the machine, other users' included."""
    temp = tempfile.mkdtemp(prefix="ray")
    port = free_port()
    auth = {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": secrets.token_hex(32)}
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RAY_USAGE_STATS_ENABLED": "0", **auth}
    common = ["--node-ip-address", "127.0.0.1", "--num-cpus", str(cpus_per_node), "--block"]
    logs = open(Path(temp) / "ray_start.log", "w")
    head = subprocess.Popen([*ray_command(), "start", "--head", "--port", str(port), "--temp-dir", temp,
                             "--include-dashboard=false", *common], env=env, stdout=logs, stderr=subprocess.STDOUT)
    nodes = [head]
    try:
        address = f"127.0.0.1:{port}"
        wait_for_nodes(address, 1, env)
        nodes.append(subprocess.Popen([*ray_command(), "start", "--address", address, *common], env=env,
                                      stdout=logs, stderr=subprocess.STDOUT))
        wait_for_nodes(address, 2, env)
        yield address, auth
    finally:
        for p in reversed(nodes):
            p.terminate()
        for p in reversed(nodes):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        logs.close()
        shutil.rmtree(temp, ignore_errors=True)


def wait_for_nodes(address: str, n: int, env: dict, timeout_s: float = 60.0) -> None:
    """Until `ray status` counts ``n`` active nodes (RuntimeError with its output after ``timeout_s``)."""
    deadline = time.monotonic() + timeout_s
    out = ""
    while time.monotonic() < deadline:
        r = subprocess.run([*ray_command(), "status", "--address", address], env=env, capture_output=True, text=True)
        out = r.stdout + r.stderr
        active = out.split("Active:")[-1].split("Pending:")[0] if "Active:" in out else ""
        if active.count("node_") >= n:
            return
        time.sleep(1.0)
    raise RuntimeError(f"ray status never showed {n} nodes:\n{out[-2000:]}")
