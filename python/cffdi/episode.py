"""One closed-loop episode: truth dynamics, the nominal attitude controller and, per camera
frame, a row of the time series; the summary and the time series follow DESIGN.md's contract.
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from cffdi._core import NadirPointingController, state_difference
from cffdi.errors import CffdiError
from cffdi.simulation import Simulation

METHODS = ("none",)


@dataclass
class EpisodeResult:
    """The time series (one row per camera frame) and the summary of an episode."""

    columns: list[str]
    rows: NDArray[np.float64]
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)

    def column(self, name: str) -> NDArray[np.float64]:
        """One column of the time series by name."""
        try:
            return self.rows[:, self.columns.index(name)]
        except ValueError:
            raise CffdiError(f"no column {name!r}; columns are {self.columns}") from None


def state_columns() -> list[str]:
    """Names of the truth-state columns, in state order."""
    return [
        *(f"p_{a}_m" for a in "xyz"),
        *(f"v_{a}_m_s" for a in "xyz"),
        *(f"q_{a}" for a in "wxyz"),
        *(f"omega_{a}_rad_s" for a in "xyz"),
    ]


COLUMNS = [
    "t_s",
    *state_columns(),
    *(f"torque_{a}_nm" for a in "xyz"),
    "pointing_error_deg",
    "tracking_error",
]


def tracking_error(sim: Simulation, x: NDArray[np.float64]) -> float:
    """|x ⊖ x_d| with x_d the nadir-pointing reference: attitude (rad) and rate (rad/s) parts.

    The reference shares x's position and velocity, so only attitude and rate contribute; this
    is the deviation that the planner's penalty P(u) = max(0, |x - x_d| - eps) weighs.
    """
    return float(np.linalg.norm(state_difference(x, sim.controller.reference(x))))


def run_episode(
    sim: Simulation,
    *,
    method: str = "none",
    seed: int | None = None,
    progress: bool | None = None,
) -> EpisodeResult:
    """Fly the scenario's closed loop for its duration; `seed` overrides the scenario's.

    The process noise is drawn from one numpy Generator seeded here, so a seed gives the same
    numbers on every run. `progress=None` shows a bar only on a terminal.
    """
    if method not in METHODS:
        raise CffdiError(f"method must be one of {METHODS}, got {method!r}")
    scenario = sim.scenario
    seed = scenario.seed if seed is None else int(seed)
    if seed < 0:
        raise CffdiError(f"seed must be >= 0, got {seed}")
    rng = np.random.default_rng(seed)
    dt = sim.dynamics_dt_s
    x = sim.initial_state.copy()
    rows = np.empty((sim.frame_count, len(COLUMNS)))
    torque = sim.controller.torque(x)
    times: dict[str, list[float]] = {"dynamics": [], "control": []}

    # tqdm's disable=None means: show the bar only when writing to a terminal.
    disable = None if progress is None else not progress
    frames = tqdm(range(sim.frame_count), desc="episode", unit="frame", disable=disable)
    for k in frames:
        rows[k] = _row(sim, k * sim.steps_per_frame * dt, x, torque)
        if k + 1 < sim.frame_count:
            x, torque = _fly_one_frame(sim, x, rng, times)

    result = EpisodeResult(columns=list(COLUMNS), rows=rows, summary={})
    result.summary = _summary(sim, method, seed, result, times)
    return result


def _fly_one_frame(
    sim: Simulation,
    x: NDArray[np.float64],
    rng: np.random.Generator,
    times: dict[str, list[float]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Integrate from one camera frame to the next, the controller running at the dynamics rate."""
    dt = sim.dynamics_dt_s
    t_control = t_dynamics = 0.0
    torque = np.zeros(3)
    for _ in range(sim.steps_per_frame):
        t0 = time.perf_counter()
        torque = sim.controller.torque(x)  # saturated by the wheels model
        t1 = time.perf_counter()
        noise = rng.normal(0.0, sim.process_noise_sigma)
        x = sim.dynamics.step(x, torque, dt, noise)
        t2 = time.perf_counter()
        t_control += t1 - t0
        t_dynamics += t2 - t1
    times["control"].append(1e3 * t_control)
    times["dynamics"].append(1e3 * t_dynamics)
    return x, torque


def _row(
    sim: Simulation, t: float, x: NDArray[np.float64], torque: NDArray[np.float64]
) -> list[float]:
    pointing = np.degrees(NadirPointingController.pointing_error(x))
    return [t, *x, *torque, pointing, tracking_error(sim, x)]


def _rms(values: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def _summary(
    sim: Simulation,
    method: str,
    seed: int,
    result: EpisodeResult,
    times: dict[str, list[float]],
) -> dict[str, Any]:
    scenario = sim.scenario
    pointing = result.column("pointing_error_deg")
    return {
        "scenario": scenario.name,
        "method": method,
        "seed": seed,
        "mode": scenario.mode,
        "true_fault": "none",
        "severity": "none",
        "fault_onset_s": None,
        "duration_s": float(result.column("t_s")[-1]),
        "frames": int(result.rows.shape[0]),
        "tracking_error_rms": _rms(result.column("tracking_error")),
        "pointing_error_rms_deg": _rms(pointing),
        "pointing_error_max_deg": float(np.max(pointing)),
        "step_time_ms": {name: float(np.median(v)) if v else 0.0 for name, v in times.items()},
    }


def write_outputs(result: EpisodeResult, out_dir: Path) -> list[Path]:
    """Write summary.json and timeseries.csv into `out_dir` (created if needed)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    summary_path = out_dir / "summary.json"
    series_path = out_dir / "timeseries.csv"
    summary_path.write_text(json.dumps(result.summary, indent=2, sort_keys=False) + "\n")
    with series_path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(result.columns)
        writer.writerows(_format_rows(result.rows))
    return [summary_path, series_path]


def _format_rows(rows: NDArray[np.float64]) -> Sequence[list[str]]:
    return [[repr(float(v)) for v in row] for row in rows]


def read_timeseries(path: Path) -> tuple[list[str], NDArray[np.float64]]:
    """Read a timeseries.csv written by :func:`write_outputs`."""
    with path.open(newline="") as f:
        reader = csv.reader(f)
        columns = next(reader)
        rows = np.array([[float(v) for v in row] for row in reader], dtype=np.float64)
    return columns, rows.reshape(-1, len(columns))
