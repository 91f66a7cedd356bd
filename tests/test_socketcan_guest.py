"""The SocketCAN tier (tests/socketcan/) where this host's kernel has no CAN: run inside a user-mode Linux guest
with vcan0 up (lab/vcan/uml_guest.py) and pass there. On a Linux host with vcan the tier runs directly instead;
where neither is possible this test says why it cannot run."""

import sys
from pathlib import Path

import pytest

from lab.vcan.uml_guest import guest_unavailable, host_has_vcan, run_in_guest

# Run alone but beside the other guest (tests/exclusive_lock.py): the guest's timing windows (timeouts of 100–300 ms) are the host's CPU
pytestmark = pytest.mark.exclusive(group="guest kernel")

REPO = Path(__file__).resolve().parents[1]


def test_the_socketcan_tier_passes_inside_the_guest():
    if host_has_vcan():
        pytest.skip("this host has vcan0: tests/socketcan runs directly in this session")
    reason = guest_unavailable()
    if reason is not None:
        pytest.skip(f"no SocketCAN here and no guest: {reason}")
    result = run_in_guest([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/socketcan"],
                          cwd=REPO, timeout_s=900)
    print(result.output)
    assert result.ok, f"exit {result.returncode}\n{result.output[-4000:]}\n{result.boot_log[-2000:]}"
    assert " passed" in result.output and " failed" not in result.output and " skipped" not in result.output


def test_offroad_vcan_guest_runs_a_command_with_vcan0_up(capsys):
    from offroad.main import main

    if host_has_vcan():
        pytest.skip("this host has vcan0: no guest needed")
    reason = guest_unavailable()
    if reason is not None:
        pytest.skip(f"no SocketCAN here and no guest: {reason}")
    assert main(["vcan-guest", "--", "ip", "-details", "link", "show", "vcan0"]) == 0
    out = capsys.readouterr().out
    assert "vcan0" in out and "UP" in out and "vcan" in out.split("vcan0", 1)[1]  # `ip -details`: "vcan" kind
    assert main(["vcan-guest", "--", "sh", "-c", "exit 3"]) == 3  # the command's own exit status
