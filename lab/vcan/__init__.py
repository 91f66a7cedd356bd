"""SocketCAN on vcan where the host's kernel has none: a user-mode Linux guest (lab/vcan/uml_guest.py), and the
same guest booted with systemd as PID 1 for the service's unit files (lab/vcan/systemd_guest.py)."""
