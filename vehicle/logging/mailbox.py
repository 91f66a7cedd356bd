"""What the runtime log's mailbox holds besides ready bytes: a payload the writer thread builds, and a batch
of records queued as one entry (runtime_log.py, record_batch.py). Plain slotted classes: one or more of them
is made for most records of the 100 Hz loop, where a frozen dataclass's construction costs 3× as much."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


class Deferred:
    """A payload built on the writer thread: ``make(*args)``, a JSON mapping (``message_type`` None), the
    serialised bytes (``bytes``) or a message of the protobuf class ``message_type``. Not changed after."""

    __slots__ = ("make", "message_type", "args")

    def __init__(self, make: Callable[..., Any], message_type: type | None, args: tuple = ()) -> None:
        self.make, self.message_type, self.args = make, message_type, args


class Batch:
    """Mailbox items (topic, info, payload, log_ns, sequence) queued as one entry, in order."""

    __slots__ = ("items",)

    def __init__(self, items: list) -> None:
        self.items = items
