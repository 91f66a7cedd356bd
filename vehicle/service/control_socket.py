"""The running service's local control interface: a Unix socket that ``offroad ctl`` talks to.

One JSON line each way. A client sends ``{"request": "status" | "engage" | "disengage" | "reset"}``; the
server answers ``{"ok": bool, "request": ..., "outcome": words, "status": {...}}``. A request other than
``status`` goes through the control loop's mailbox (vehicle/runtime/operator_requests.py) exactly as an
operator panel's button does, and the answer waits for the loop to act on it (at most ``answer_timeout_s``),
so ``offroad ctl engage`` says whether the gate engaged or which precondition failed.

Who may use it is the file system's business: the socket is created with ``mode`` (0o660 by default:
the service's user and group; the systemd unit's ``RuntimeDirectory`` holds it), so the permission to
engage a vehicle is the permission to open that file. A stale socket left by a killed service is
replaced; one that still answers (another instance) is refused at start.
"""

from __future__ import annotations

import json
import os
import socket
import stat
import threading
from collections.abc import Callable
from pathlib import Path

from can_dbc.values import OperatorRequest
from foundation.realtime.thread_scheduling import ThreadRole, enter_thread
from vehicle.runtime.operator_requests import SOCKET_SOURCE, OperatorRequests

REQUESTS = {"engage": OperatorRequest.ENGAGE, "disengage": OperatorRequest.DISENGAGE,
            "reset": OperatorRequest.RESET_ESTOP}
MAX_LINE_BYTES = 4096  # a request is a few dozen bytes: a longer line is refused, not buffered


class ControlSocketError(OSError):
    """The socket cannot be served or reached; the message names the path and why (the CLI reports an
    OSError by its message and exits 2)."""


class ControlServer:
    """Serves the control socket on its own thread (daemon); ``close`` stops it and removes the file."""

    def __init__(self, path: str | Path, requests: OperatorRequests, status: Callable[[], dict],
                 mode: int = 0o660, answer_timeout_s: float = 2.0):
        self.path = Path(path)
        self.requests, self.status, self.answer_timeout_s = requests, status, float(answer_timeout_s)
        self.served = 0
        self.refused = 0  # malformed or unknown requests
        _replace_stale(self.path)
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        old = os.umask(0o777 & ~mode)  # created with ``mode`` from the start: never briefly open to others
        try:
            self._sock.bind(str(self.path))
        except OSError as exc:
            self._sock.close()
            raise ControlSocketError(f"{self.path}: cannot create the control socket ({exc.strerror})") from None
        finally:
            os.umask(old)
        os.chmod(self.path, mode)
        self._sock.listen(4)
        self._sock.settimeout(0.2)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="control-socket", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._sock.close()
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass

    def __enter__(self) -> ControlServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _serve(self) -> None:
        enter_thread(ThreadRole.SERVICE)  # its scheduling under [realtime]
        while not self._stop.is_set():
            try:
                conn, _ = self._sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            with conn:
                conn.settimeout(1.0)
                try:
                    reply = self._answer(_read_line(conn))
                except (OSError, ValueError) as exc:
                    self.refused += 1
                    reply = {"ok": False, "outcome": f"bad request: {exc}"}
                try:
                    conn.sendall((json.dumps(reply) + "\n").encode())
                except OSError:
                    pass

    def _answer(self, line: str) -> dict:
        try:
            message = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"not JSON ({exc.msg})") from None
        name = message.get("request") if isinstance(message, dict) else None
        if name == "status":
            self.served += 1
            return {"ok": True, "request": name, "outcome": "status", "status": self.status()}
        if name not in REQUESTS:
            raise ValueError(f"unknown request {name!r}; requests: status, {', '.join(REQUESTS)}")
        ticket = self.requests.post(REQUESTS[name], SOCKET_SOURCE)
        self.served += 1
        if not ticket.wait(self.answer_timeout_s):
            return {"ok": False, "request": name, "status": self.status(),
                    "outcome": f"no answer from the control loop within {self.answer_timeout_s:g} s"}
        return {"ok": ticket.accepted, "request": name, "outcome": ticket.outcome, "status": self.status()}


def send_request(path: str | Path, request: str, timeout_s: float = 5.0) -> dict:
    """One request to the service's socket at ``path`` and its answer; ControlSocketError naming the path
    where no service listens or the answer is not one."""
    path = Path(path)
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(timeout_s)
        try:
            sock.connect(str(path))
            sock.sendall((json.dumps({"request": request}) + "\n").encode())
            line = _read_line(sock)
        except FileNotFoundError:
            raise ControlSocketError(f"{path}: no control socket (is `offroad run` running with [control] "
                                     f"socket set to this path?)") from None
        except PermissionError:
            raise ControlSocketError(f"{path}: permission denied (the socket's group may use it)") from None
        except (ConnectionRefusedError, TimeoutError, OSError) as exc:
            raise ControlSocketError(f"{path}: no answer from the service ({exc})") from None
    try:
        return json.loads(line)
    except json.JSONDecodeError:
        raise ControlSocketError(f"{path}: the answer is not JSON: {line[:80]!r}") from None


def _read_line(conn: socket.socket) -> str:
    data = b""
    while b"\n" not in data:
        chunk = conn.recv(1024)
        if not chunk:
            break
        data += chunk
        if len(data) > MAX_LINE_BYTES:
            raise ValueError(f"line longer than {MAX_LINE_BYTES} bytes")
    return data.split(b"\n", 1)[0].decode("utf-8", errors="replace")


def _replace_stale(path: Path) -> None:
    """Remove a socket file no service answers on; refuse a live one or a file that is not a socket."""
    try:
        st = path.lstat()
    except FileNotFoundError:
        return
    if not stat.S_ISSOCK(st.st_mode):
        raise ControlSocketError(f"{path}: exists and is not a socket; refusing to replace it")
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as probe:
        probe.settimeout(0.5)
        try:
            probe.connect(str(path))
        except (ConnectionRefusedError, FileNotFoundError):
            path.unlink(missing_ok=True)  # a killed service's socket
            return
        except OSError as exc:
            raise ControlSocketError(f"{path}: cannot check the existing socket ({exc})") from None
    raise ControlSocketError(f"{path}: another service answers on this control socket")
