"""Worst-case bus load of the protocol, from the DBC's cycle times.

Frame length with worst-case bit stuffing (Davis, Burns, Bril, Lukkien, "Controller Area Network
(CAN) schedulability analysis: refuted, revisited and revised", Real-Time Systems 35, 2007, eq. 3):
a standard (11-bit id) data frame of n bytes occupies at most ``8n + 47 + floor((34 + 8n − 1) / 4)``
bit times including the 3-bit interframe space; for n = 8 that is 64 + 47 + 24 = 135 bits.
An extended (29-bit id) frame: ``8n + 67 + floor((54 + 8n − 1) / 4)``.
"""

from __future__ import annotations

from dataclasses import dataclass

from cantools.database.can import Database

from can_dbc.database import bus_baudrate_bps

MS_PER_S = 1000


def worst_case_frame_bits(dlc: int, extended_id: bool = False) -> int:
    """Bit times of one classic CAN data frame of ``dlc`` bytes (0–8) with worst-case stuffing and IFS."""
    if not 0 <= dlc <= 8:
        raise ValueError(f"classic CAN DLC must be 0..8, got {dlc}")
    if extended_id:
        return 8 * dlc + 67 + (54 + 8 * dlc - 1) // 4
    return 8 * dlc + 47 + (34 + 8 * dlc - 1) // 4


@dataclass(frozen=True)
class MessageLoad:
    """One message's share of the bus."""

    name: str
    frame_id: int
    frames_per_s: float
    frame_bits: int

    @property
    def bits_per_s(self) -> float:
        return self.frames_per_s * self.frame_bits


def message_loads(db: Database) -> list[MessageLoad]:
    """Every cyclic message of ``db`` (event messages without a cycle time carry no periodic load)."""
    return [MessageLoad(m.name, m.frame_id, MS_PER_S / m.cycle_time, worst_case_frame_bits(m.length, m.is_extended_frame))
            for m in sorted(db.messages, key=lambda m: m.frame_id) if m.cycle_time]


def bus_load_fraction(db: Database) -> float:
    """Σ frames/s × worst-case frame bits / bus bit rate (the DBC's ``Baudrate``)."""
    return sum(m.bits_per_s for m in message_loads(db)) / bus_baudrate_bps(db)
