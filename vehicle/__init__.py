"""Onboard runtime of offroad-pilot: configuration, geodesy, rates, CLI and (later) the CAN control loop."""
