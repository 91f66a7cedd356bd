"""Argument types shared by the commands: a bad value is a usage error naming the option (argparse prints
``argument --duration: ...``), never a run that does nothing or never ends."""

from __future__ import annotations

import argparse
import math
from typing import Callable, TypeVar

T = TypeVar("T", int, float)


def _checked(text: str, convert: Callable[[str], T], what: str, ok: Callable[[T], bool], rule: str) -> T:
    """``convert(text)`` where it parses (else "is not WHAT") and ``ok`` holds (else the rule)."""
    try:
        value = convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
    if not ok(value):
        raise argparse.ArgumentTypeError(f"{text!r} {rule}")
    return value


def positive_float(text: str) -> float:
    """A finite number above 0: a duration, a timeout, a time budget (0, negative, inf and nan refused)."""
    return _checked(text, float, "a number", lambda v: math.isfinite(v) and v > 0.0, "must be a finite number above 0")


def non_negative_float(text: str) -> float:
    """A finite number of at least 0: a duration where 0 means "set up, then stop at once"."""
    return _checked(text, float, "a number", lambda v: math.isfinite(v) and v >= 0.0,
                    "must be a finite number of at least 0")


def fraction(text: str) -> float:
    """A share strictly between 0 and 1."""
    return _checked(text, float, "a number", lambda v: 0.0 < v < 1.0, "must lie between 0 and 1")


def positive_int(text: str) -> int:
    """A whole number of at least 1: a count of samples, epochs, channels, steps."""
    return _checked(text, int, "a whole number", lambda v: v >= 1, "must be at least 1")


def port(text: str) -> int:
    """A UDP port, 1 to 65535."""
    return _checked(text, int, "a port number", lambda v: 1 <= v <= 65535, "is not a port (1 to 65535)")
