"""The simulated human driving the vehicle in MANNED mode (docs/design.md §6).

``HumanDriver.step(truth, now_ns) -> (left, right)``: the track speeds the driver's controls ask for,
every 10 ms cycle. Every ``decision_period_s`` it looks at the state of ``reaction_delay_s`` ago,
lays out its own lane paths (lane_paths.py), feels each on the true terrain (terrain_feel.py),
weighs the four feelings with its hidden weights for the terrain class under the vehicle, and picks
one Boltzmann-rationally (boltzmann.py). Between decisions it follows the chosen path by pure pursuit
with a slowly wandering yaw-rate error (tracking noise), at a speed that follows the terrain — slower
uphill than downhill, and on rough ground (terrain_speed.py) — and it stops at the route's end. Each
decision is kept in ``decisions`` (the hidden weights among them: the ground truth a recording keeps on
its own channel).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from sim_bridge.human.boltzmann import boltzmann_choice
from sim_bridge.human.human_config import HumanConfig
from sim_bridge.human.lane_paths import LanePaths, RouteFrame, lane_paths
from sim_bridge.human.terrain_feel import TerrainFeel
from sim_bridge.human.terrain_speed import path_grades, terrain_speed

CYCLE_S = 0.01


@dataclass(frozen=True)
class HumanDecision:
    stamp_ns: int
    terrain_class: int
    weights: tuple[float, float, float, float]  # hidden, normalised
    lane_m: float
    blend_m: float
    probability: float  # of the chosen path
    speed_mps: float


def felt_lanes(frame: RouteFrame, feel: TerrainFeel, c: HumanConfig, x: float, y: float, yaw: float, v: float,
               target_speed_mps: float) -> tuple[LanePaths, np.ndarray]:
    """The lanes a decision weighs from the state (x, y, yaw, v) and their four felt costs (n, 4): laid out
    at the speed the driver will hold (``target_speed_mps``: the last decision's, 0 before the first)."""
    s0, d0, route_heading = frame.project(x, y)
    heading_error = float(np.angle(np.exp(1j * (yaw - route_heading))))
    plan_speed = max(v, c.min_speed_mps, min(c.cruise_speed_mps, target_speed_mps or c.cruise_speed_mps))
    # Near the goal a path must be on its lane by the goal: blends no longer than the distance left.
    blends = np.minimum(np.asarray(c.blend_lengths_m), max(frame.length_m - s0 - 1.0, 3.0))
    paths = lane_paths(frame, s0, d0, heading_error, plan_speed, c.lateral_offsets_m, np.unique(blends), c.horizon_s)
    s_along = np.clip(s0 + plan_speed * np.arange(1, paths.xy.shape[1] + 1) * 0.1, 0.0, frame.length_m)  # end: straight
    tangent_heading = np.arctan2(np.interp(s_along, frame.s_m, frame.tangent[:, 1]),
                                 np.interp(s_along, frame.s_m, frame.tangent[:, 0]))
    costs = feel.costs(paths.xy, paths.offset_m, np.broadcast_to(tangent_heading, paths.offset_m.shape),
                       np.array([x, y]))
    return paths, costs


class HumanDriver:
    def __init__(self, scenario, config: HumanConfig = HumanConfig(), track_gauge_m: float = 2.0):
        self.scenario, self.config, self.gauge = scenario, config, track_gauge_m
        self.frame = RouteFrame.of(scenario.route_xy_m)
        self.feel = TerrainFeel(scenario.heightmap)
        self._rng = np.random.default_rng([config.seed, scenario.seed, 11])
        self._history: deque[tuple[int, float, float, float, float]] = deque()
        self._next_decision_ns = 0
        self.path: np.ndarray | None = None  # (H, 2) world, the path being followed
        self.decisions: list[HumanDecision] = []
        self._speed = 0.0
        self._target_speed = 0.0
        self._noise = 0.0
        self.finished = False

    def step(self, truth, now_ns: int) -> tuple[float, float]:
        c = self.config
        x, y = float(truth.position_m[0]), float(truth.position_m[1])
        yaw = float(truth.rpy_rad[2])
        v = float(np.hypot(truth.velocity_mps[0], truth.velocity_mps[1]))
        self._history.append((now_ns, x, y, yaw, v))
        delay_ns = int(c.reaction_delay_s * 1e9)
        while len(self._history) > 1 and self._history[1][0] <= now_ns - delay_ns:
            self._history.popleft()
        if now_ns >= self._next_decision_ns:
            self._decide(*self._history[0][1:], now_ns)
            self._next_decision_ns = now_ns + int(c.decision_period_s * 1e9)
        s, _, _ = self.frame.project(x, y)
        remaining = self.frame.length_m - s
        target = self._target_speed
        if remaining < target ** 2 / (2 * c.accel_mps2) + 1.0:  # brake to stand on the goal
            target = 0.0 if remaining < 1.0 else min(target, float(np.sqrt(2 * c.accel_mps2 * max(remaining - 1.0, 0))))
        self.finished = remaining < 1.0 and v < 0.2
        step = c.accel_mps2 * CYCLE_S
        self._speed = float(np.clip(target, self._speed - step, self._speed + step))
        curvature = self._pursuit(x, y, yaw)
        # tracking noise: an Ornstein-Uhlenbeck yaw-rate error, σ = steering_noise_radps, τ = …_tau_s
        a = CYCLE_S / c.steering_noise_tau_s
        self._noise += -a * self._noise + c.steering_noise_radps * np.sqrt(2 * a) * self._rng.standard_normal()
        omega = self._speed * curvature + (self._noise if self._speed > 0.1 else 0.0)
        half = 0.5 * omega * self.gauge
        return self._speed - half, self._speed + half

    def _decide(self, x: float, y: float, yaw: float, v: float, now_ns: int) -> None:
        c = self.config
        klass = int(self.scenario.class_at(x, y))
        w = np.asarray(c.weights_for(klass))
        paths, costs = felt_lanes(self.frame, self.feel, c, x, y, yaw, v, self._target_speed)
        f = costs @ w
        k, probability = boltzmann_choice(f, c.temperature, self._rng)
        self.path = paths.xy[k]
        ahead = np.vstack([[x, y], self.path[: max(2, int(c.lookahead_s * 10) * 2)]])
        climb, descent = path_grades(ahead, self.scenario.heightmap.height_at(ahead[:, 0], ahead[:, 1]))
        sigma = float(np.sqrt(np.mean(self.feel.variance_at(ahead[1:, 0], ahead[1:, 1]))))
        self._target_speed = terrain_speed(c.cruise_speed_mps, c.min_speed_mps, climb, descent, sigma,
                                           c.uphill_slowdown, c.downhill_slowdown, c.roughness_slowdown_per_m)
        self.decisions.append(HumanDecision(now_ns, klass, tuple(float(a) for a in w), float(paths.end_offset_m[k]),
                                            float(paths.blend_m[k]), probability, self._target_speed))

    def _pursuit(self, x: float, y: float, yaw: float) -> float:
        """Pure-pursuit curvature towards the point of the path a look-ahead distance ahead."""
        if self.path is None:
            return 0.0
        look = max(3.0, self._speed * self.config.lookahead_s)
        d = np.hypot(self.path[:, 0] - x, self.path[:, 1] - y)
        ahead = np.flatnonzero(d >= look)
        gx, gy = self.path[ahead[0]] if len(ahead) else self.path[-1]
        c, s = np.cos(yaw), np.sin(yaw)
        lx, ly = c * (gx - x) + s * (gy - y), -s * (gx - x) + c * (gy - y)
        dist2 = lx * lx + ly * ly
        return float(np.clip(2.0 * ly / max(dist2, 1e-6), -0.2, 0.2))
