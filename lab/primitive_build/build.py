"""Build a primitive library: pose every problem (problems.py), solve it with IPOPT (transcription.py),
store it in float32 and verify the stored primitive with CVODES (verify.py).

Parallel and deterministic: the problems are split into one chunk per speed bin, independent of the number
of workers; each chunk gets a fresh solver in its worker process and results are put back in index order,
so a build with 1 or N workers gives bit-identical arrays.

Every problem ends in exactly one of three states, all listed in the ``BuildReport`` by name:
feasible (solved and verified), infeasible (not posable, or IPOPT found no solution), unverified (IPOPT
solved it but the CVODES check failed — masked out of the library, and a defect to look at).
"""

from __future__ import annotations

import multiprocessing
import time
from dataclasses import dataclass

import numpy as np

from lab.primitive_build.problems import PrimitiveProblem, enumerate_problems
from lab.primitive_build.transcription import PrimitiveSolver
from lab.primitive_build.vehicle_models import make_model
from lab.primitive_build.verify import CvodesVerifier
from planning.primitives.config import VEHICLE_NAMES, PrimitiveConfig
from planning.primitives.library import PrimitiveLibrary

FEASIBLE, INFEASIBLE, UNVERIFIED = "feasible", "infeasible", "unverified"


@dataclass(frozen=True)
class ProblemOutcome:
    """What became of one problem. ``reason``: None when feasible. ``solve_time_s``: IPOPT + CVODES time,
    0 for a problem that could not be posed (``solver_status`` "not posed")."""

    index: int
    name: str
    status: str
    reason: str | None
    solver_status: str
    iterations: int
    solve_time_s: float
    max_position_error_m: float


@dataclass(frozen=True)
class BuildReport:
    vehicle: str
    outcomes: tuple[ProblemOutcome, ...]
    wall_time_s: float
    workers: int

    @property
    def feasible_count(self) -> int:
        return sum(o.status == FEASIBLE for o in self.outcomes)

    @property
    def infeasible(self) -> tuple[ProblemOutcome, ...]:
        return tuple(o for o in self.outcomes if o.status == INFEASIBLE)

    @property
    def unverified(self) -> tuple[ProblemOutcome, ...]:
        return tuple(o for o in self.outcomes if o.status == UNVERIFIED)

    def solve_times_s(self) -> np.ndarray:
        """Build time (IPOPT + CVODES) of every problem handed to IPOPT, in index order."""
        return np.array([o.solve_time_s for o in self.outcomes if o.solver_status != "not posed"])

    def summary(self) -> str:
        """Multi-line text: counts, time per primitive, then every infeasible and unverified problem by name."""
        times = self.solve_times_s()
        lines = [f"{self.vehicle}: {len(self.outcomes)} problems, {self.feasible_count} feasible, "
                 f"{len(self.infeasible)} infeasible, {len(self.unverified)} unverified; "
                 f"{self.wall_time_s:.1f} s on {self.workers} worker(s)"]
        if len(times):
            lines.append(f"time per solved problem: p50 {np.percentile(times, 50) * 1e3:.0f} ms, "
                         f"p99 {np.percentile(times, 99) * 1e3:.0f} ms")
        worst = max((o.max_position_error_m for o in self.outcomes if o.status == FEASIBLE), default=float("nan"))
        lines.append(f"CVODES re-integration: worst position error {worst:.2e} m")
        lines += [f"  unverified {o.name}: {o.reason}" for o in self.unverified]
        lines += [f"  infeasible {o.name}: {o.reason}" for o in self.infeasible]
        return "\n".join(lines)


@dataclass(frozen=True)
class _Solved:
    outcome: ProblemOutcome
    states: np.ndarray | None  # (N, 5) float32 library states
    controls: np.ndarray | None  # (N − 1, n_u) float32


def _solve_chunk(task: tuple[int, str, PrimitiveConfig, tuple[int, ...]]) -> tuple[int, list[_Solved]]:
    """Worker: solve and verify the problems ``indices`` with a fresh solver. Returns (chunk id, results)."""
    chunk_id, vehicle, config, indices = task
    model = make_model(vehicle, config)
    problems = enumerate_problems(config, model)
    solver = PrimitiveSolver(model, config)
    verifier = CvodesVerifier(model, config)
    to_library = model.to_library.map(config.intervals + 1)
    out: list[_Solved] = []
    for i in indices:
        out.append(_solve_one(problems[i], solver, verifier, to_library))
    return chunk_id, out


def _solve_one(problem: PrimitiveProblem, solver: PrimitiveSolver, verifier: CvodesVerifier, to_library) -> _Solved:
    if problem.reason is not None:
        return _Solved(ProblemOutcome(problem.index, problem.name, INFEASIBLE, problem.reason, "not posed", 0,
                                      0.0, float("nan")), None, None)
    t0 = time.perf_counter()
    result = solver.solve(problem)
    if not result.solved:
        elapsed = time.perf_counter() - t0
        return _Solved(ProblemOutcome(problem.index, problem.name, INFEASIBLE, f"IPOPT: {result.status}",
                                      result.status, result.iterations, elapsed, float("nan")), None, None)
    states = np.asarray(to_library(result.states.T)).T.astype(np.float32)
    controls = result.controls.astype(np.float32)
    check = verifier.verify(states, controls)  # what is verified is what is stored
    elapsed = time.perf_counter() - t0
    status = FEASIBLE if check.ok else UNVERIFIED
    outcome = ProblemOutcome(problem.index, problem.name, status, check.reason, result.status, result.iterations,
                             elapsed, check.max_position_error_m)
    return _Solved(outcome, states if check.ok else None, controls if check.ok else None)


def build_library(vehicle: str, config: PrimitiveConfig | None = None, workers: int = 2,
                  progress: bool = True, ray_address: str | None = None) -> tuple[PrimitiveLibrary, BuildReport]:
    """Solve every (speed bin × curvature bin × behaviour) problem of ``config`` (default PrimitiveConfig())
    for ``vehicle`` on ``workers`` processes (1: in this process), or one Ray task per speed bin with
    ``ray_address`` ("local" or a cluster's HOST:PORT, lab/cluster/sweep.py; a speed bin's solutions come
    back by value, a few kB), with a tqdm progress bar when ``progress``. ValueError for an unknown
    vehicle or workers < 1."""
    if vehicle not in VEHICLE_NAMES:
        raise ValueError(f"unknown vehicle {vehicle!r}: expected one of {', '.join(VEHICLE_NAMES)}")
    if workers < 1:
        raise ValueError(f"workers must be ≥ 1, got {workers}")
    config = PrimitiveConfig() if config is None else config
    model = make_model(vehicle, config)
    problems = enumerate_problems(config, model)
    per_speed = len(config.curvature_bins_per_m) * len(config.behaviours)
    tasks = [(c, vehicle, config, tuple(range(c * per_speed, (c + 1) * per_speed)))
             for c in range(len(config.speed_bins_mps))]
    from tqdm import tqdm  # imported here: only a build needs it

    t0 = time.perf_counter()
    chunks: dict[int, list[_Solved]] = {}
    with tqdm(total=len(problems), desc=f"primitives {vehicle}", unit="ocp", disable=not progress) as bar:
        if ray_address is not None:
            from lab.cluster.sweep import Sweep

            with Sweep(workers, ray_address) as sweep:
                for task in tasks:
                    sweep.submit(task[0], _solve_chunk, task)
                for _, (cid, res) in sweep.completed():
                    chunks[cid] = res
                    bar.update(len(res))
        elif workers == 1:
            for task in tasks:
                cid, res = _solve_chunk(task)
                chunks[cid] = res
                bar.update(len(res))
        else:
            with multiprocessing.get_context("spawn").Pool(min(workers, len(tasks))) as pool:
                for cid, res in pool.imap_unordered(_solve_chunk, tasks):
                    chunks[cid] = res
                    bar.update(len(res))
    solved = [s for c in sorted(chunks) for s in chunks[c]]
    wall = time.perf_counter() - t0
    library = _assemble(vehicle, config, model.control_names, problems, solved)
    return library, BuildReport(vehicle, tuple(s.outcome for s in solved), wall, workers)


def _assemble(vehicle: str, config: PrimitiveConfig, control_names: tuple[str, ...],
              problems: list[PrimitiveProblem], solved: list[_Solved]) -> PrimitiveLibrary:
    n = config.intervals
    count = len(problems)
    states = np.full((count, n + 1, 5), np.nan, np.float32)
    controls = np.full((count, n, len(control_names)), np.nan, np.float32)
    feasible = np.zeros(count, bool)
    for s in solved:
        if s.outcome.status == FEASIBLE:
            states[s.outcome.index] = s.states
            controls[s.outcome.index] = s.controls
            feasible[s.outcome.index] = True
    n_v, n_k = len(config.speed_bins_mps), len(config.curvature_bins_per_m)
    end = np.array([[p.end_speed_idx if 0 <= p.end_speed_idx < n_v else -1,
                     p.end_curvature_idx if 0 <= p.end_curvature_idx < n_k else -1] for p in problems])
    return PrimitiveLibrary(
        vehicle=vehicle, config=config,
        speed_bins_mps=np.array(config.speed_bins_mps), curvature_bins_per_m=np.array(config.curvature_bins_per_m),
        behaviour_names=tuple(config.behaviours), control_names=tuple(control_names),
        duration_s=config.duration_s, t_s=np.arange(n + 1) * config.sample_period_s,
        states=states, controls=controls,
        start_bin=np.array([[p.speed_idx, p.curvature_idx] for p in problems]),
        end_bin=end, behaviour=np.array([p.behaviour_idx for p in problems]), feasible=feasible,
    )
