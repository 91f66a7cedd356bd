"""CAN I/O of the controller: receive thread, frame validation, allow-listed transmit (docs/design.md §5)."""

from vehicle.can_io.receiver import CanReceiveThread
from vehicle.can_io.rx_validator import RxReason, RxResult, RxValidator
from vehicle.can_io.transmitter import CanTransmitter, allowed_ids_for_sender

__all__ = ["CanReceiveThread", "CanTransmitter", "RxReason", "RxResult", "RxValidator", "allowed_ids_for_sender"]
