"""The CAN protocol of the tracked vehicle (DBC files read by cantools)."""
