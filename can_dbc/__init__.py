"""The CAN protocol of the tracked vehicle (DBC files read by cantools; docs/can_protocol.md)."""

from can_dbc.database import bus_baudrate_bps, cycle_time_ns, load_database
from can_dbc.packer import CanPacker
from can_dbc.parser import CanParser, DecodeResult, RejectReason

__all__ = ["CanPacker", "CanParser", "DecodeResult", "RejectReason", "bus_baudrate_bps", "cycle_time_ns",
           "load_database"]
