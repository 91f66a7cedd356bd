"""A polled NMEA batch into the cycle's ``EstimatorInputs``.

The estimator takes one fix and one heading per 100 Hz cycle; a 10 Hz receiver delivers at most one of
each per cycle, so the newest is the only one in practice. A fix or heading already in the inputs (the CAN
INS's) is replaced only by a newer one.
"""

from __future__ import annotations

import dataclasses

from vehicle.estimation.estimator_inputs import EstimatorInputs
from vehicle.gnss.nmea_decoder import NmeaBatch


def with_nmea(inputs: EstimatorInputs, batch: NmeaBatch) -> EstimatorInputs:
    """``inputs`` with the batch's newest fix as ``gnss`` and newest heading as ``heading``."""
    fix, heading = batch.newest_fix, batch.newest_heading
    changes = {}
    if fix is not None and (inputs.gnss is None or fix.stamp_ns >= inputs.gnss.stamp_ns):
        changes["gnss"] = fix
    if heading is not None and (inputs.heading is None or heading.stamp_ns >= inputs.heading.stamp_ns):
        changes["heading"] = heading
    return dataclasses.replace(inputs, **changes) if changes else inputs
