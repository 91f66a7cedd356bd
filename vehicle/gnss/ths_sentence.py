"""THS (true heading and status, NMEA 0183 4.x) as a pynmea2 sentence type; pynmea2 1.19 has HDT but not THS.

``$--THS,x.x,a*hh``: the heading in degrees from true north, and a mode — A autonomous, E estimated (dead
reckoning), M manual input, S simulator, V not valid. Defining the class registers it with pynmea2 (its
metaclass files every ``TalkerSentence`` subclass under its name), which is pynmea2's way of adding a type.
"""

from __future__ import annotations

from decimal import Decimal

import pynmea2


class THS(pynmea2.TalkerSentence):
    fields = (
        ("Heading", "heading", Decimal),
        ("Mode", "mode"),
    )
