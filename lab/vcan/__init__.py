"""SocketCAN on vcan where the host's kernel has none: a user-mode Linux guest (lab/vcan/uml_guest.py)."""
