"""A controller and a simulated vehicle on one virtual CAN bus (lockstep), built from defaults: the
reliability tests, the loop benchmark and quick experiments use it."""

from __future__ import annotations

import numpy as np

from can_dbc.database import load_database
from foundation.geo.local_utm import LocalUtmFrame
from lab.harness.lockstep_hil import LockstepHil
from sim_bridge.sim_config import GnssConfig, SimConfig, TerrainConfig
from sim_bridge.simulated_vehicle import SimulatedVehicle
from sim_bridge.terrain.registry import make_scenario
from vehicle.runtime.build import build_controller
from vehicle.runtime.runtime_config import PlannerConfig, RouteConfig, RuntimeConfig, SafetyConfig

EXTENT_M = 100.0


class Run:
    """Builds and owns the pair; ``trace`` records each cycle's gate state, command and truth."""

    def __init__(self, scenario="base", gnss: GnssConfig = GnssConfig(), planner=None,
                 safety: SafetyConfig = SafetyConfig(engage_when_ready=True), protocol=None, nmea=None,
                 secoc_key: bytes | None = None):
        """``protocol``: the vehicle's CAN protocol both sides speak (None: the built-in); ``nmea``: an NMEA
        source for the controller's GNSS (vehicle/gnss/), None: the GNSS frames. ``secoc_key``: the e-stop
        unit signs its ESTOP and the controller verifies ESTOP and OPERATOR_REQUEST with it (can_dbc/secoc.py;
        ``authenticator(...)`` signs for another node, an operator panel)."""
        self.db = protocol if protocol is not None else load_database()
        self.scenario = make_scenario(scenario, extent_m=EXTENT_M)
        self.sim_config = SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M), gnss=gnss)
        # The route planner unless one is given: these runs test the runtime (stops, timeouts, faults), and
        # its plans are the same every run without the 5 s warm-up of the primitive planner's clusters.
        self.config = RuntimeConfig(route=RouteConfig(file="unused.gpx"), safety=safety,
                                    planner=PlannerConfig(kind="route"))
        frame = LocalUtmFrame(self.scenario.origin_lat_deg, self.scenario.origin_lon_deg)  # = the sim's frame
        self.secoc_key = secoc_key
        self.vehicle = SimulatedVehicle(self.scenario, self.sim_config, self.db,
                                        authenticator=self.authenticator(["ESTOP"]))
        self.controller = build_controller(self.config, self.db, self.scenario.route_xy_m, frame, planner=planner,
                                           threaded=False, nmea=nmea,
                                           authenticator=self.authenticator(["ESTOP", "OPERATOR_REQUEST"]))
        self.hil = LockstepHil(self.controller, self.vehicle)
        self.trace: list[dict] = []

    def authenticator(self, names):
        """A SecOC signer / verifier of ``names`` under the run's key, each node its own; None without a key."""
        if self.secoc_key is None:
            return None
        from can_dbc.secoc import protocol_authenticator
        from can_dbc.vehicle_protocol import as_protocol

        return protocol_authenticator(as_protocol(self.db), self.secoc_key, names)

    def _record(self, hil: LockstepHil) -> None:
        out, est = self.controller.gate_output, self.controller.estimate
        truth = self.vehicle.truth()
        self.trace.append({"t_ns": hil.now_ns - 10_000_000, "state": out.state.name, "left": out.left_mps,
                           "right": out.right_mps, "enable": out.enable, "truth_xy": truth.position_m[:2].copy(),
                           "est_xy": np.array([est.x_m, est.y_m]), "degraded": est.degraded,
                           "speed": float(np.hypot(*truth.velocity_mps[:2]))})

    def run(self, seconds: float, each=None) -> None:
        def step(hil):
            self._record(hil)
            if each is not None:
                each(self, hil)
        self.hil.run(seconds, step)

    @property
    def t_s(self) -> float:
        return self.hil.now_ns / 1e9

    def close(self) -> None:
        self.hil.close()
        self.controller.planner.close()
        self.vehicle.close()


def first(trace, cond):
    return next((row for row in trace if cond(row)), None)
