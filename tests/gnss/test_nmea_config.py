"""NmeaConfig: strict (unknown keys are errors), every value bounded, and what the loader says about it."""

import pydantic
import pytest

from foundation.config import ConfigError, parse_config
from vehicle.gnss import NmeaConfig


def test_defaults():
    c = NmeaConfig()
    assert (c.source, c.device, c.baudrate, c.bind_host, c.port) == ("serial", "/dev/ttyUSB0", 115200, "127.0.0.1",
                                                                     10110)
    assert c.accepted_talkers == () and c.epoch_gap_s == 0.02
    assert c.uere_m(4) == 0.03 and c.uere_m(1) == 3.0 and c.uere_m(6) == 3.0  # not a position: the GPS figure


@pytest.mark.parametrize("raw, key", [
    ({"sorce": "udp"}, "sorce: unknown key"),
    ({"source": "can"}, "source:"),
    ({"baudrate": 12345}, "baudrate:"),
    ({"bind_host": "localhost"}, "bind_host:"),
    ({"port": 70000}, "port:"),
    ({"accepted_talkers": ["gp"]}, "accepted_talkers:"),
    ({"epoch_gap_s": 0.0}, "epoch_gap_s:"),
    ({"heading_std_rad": 2.0}, "heading_std_rad:"),
])
def test_bad_values_name_their_key(raw, key):
    with pytest.raises(ConfigError, match=key):
        parse_config(raw, NmeaConfig, source="nmea")


def test_frozen():
    with pytest.raises(pydantic.ValidationError):
        NmeaConfig().port = 1  # type: ignore[misc]
