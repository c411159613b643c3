"""One closed-loop episode: truth dynamics, the fault, the perception pipeline and the nominal
attitude controller acting on the pipeline's estimate, perturbed by an active FDI method
(cffdi.active); one time-series row per camera frame and a summary with DESIGN.md's keys.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from cffdi._core import (
    DiagnosisStep,
    FaultKind,
    FaultScenario,
    FrameResult,
    NadirPointingController,
    PoseStatus,
    Rng,
    dynamic_scene_torque,
    fault_name,
    quat_angle_between,
    sample_fault_scenario,
    state_difference,
    state_plus,
)
from cffdi.active import ACTIVE_METHODS, ActiveControl, Perturbation
from cffdi.diagnosis import EpisodeDiagnoser
from cffdi.errors import CffdiError
from cffdi.sampler import FAULT_KINDS
from cffdi.simulation import Simulation
from cffdi.world.sensing import perceive

METHODS = ("none", "passive", "threshold", *ACTIVE_METHODS)
TESTS = [f"r{j}" for j in range(1, 7)]
STATISTICS = [f"s{j}" for j in range(1, 7)]


def state_columns(prefix: str) -> list[str]:
    """Names of a state's columns, in state order."""
    return [
        *(f"{prefix}p_{a}_m" for a in "xyz"),
        *(f"{prefix}v_{a}_m_s" for a in "xyz"),
        *(f"{prefix}q_{a}" for a in "wxyz"),
        *(f"{prefix}omega_{a}_rad_s" for a in "xyz"),
    ]


COLUMNS = [
    "t_s",
    *state_columns(""),
    *state_columns("est_"),
    *(f"torque_{a}_nm" for a in "xyz"),
    *(f"perturbation_{a}_nm" for a in "xyz"),
    "fault_active",
    "detections",
    "associated",
    "inliers",
    "pose_status",
    "update_status",
    "position_error_m",
    "attitude_error_deg",
    "pointing_error_deg",
    "tracking_error",
    *STATISTICS,
    *TESTS,
    "fdi_detected",
    "isolated",
    *(f"w{j}" for j in range(1, 4)),
    "max_log_likelihood_ratio",
    "ei",
]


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

    def reliability(self) -> NDArray[np.float64]:
        """The normalised tests r1..r6, one row per frame (NaN before the window fills)."""
        return self.rows[:, [self.columns.index(t) for t in TESTS]]


@dataclass(frozen=True)
class FdiStepInput:
    """What the FDI receives at one step: the belief at k-1, the torque since, the r' at k."""

    t: float
    belief: NDArray[np.float64]
    covariance: NDArray[np.float64]
    torque: NDArray[np.float64]  # mean over the frame
    r: NDArray[np.float64]
    fault_active: bool  # the truth's fault at t, which the FDI never sees
    consecutive_rejections: int = 0  # the pipeline's gate rejections in a row up to k-1
    clutter_density_per_px2: float = 0.0  # its unmatched detections per square pixel at k-1
    frames_since_correction: int = 0  # its frames in a row up to k-1 without a pose correction
    error_covariance: NDArray[np.float64] | None = None  # its estimate's error covariance at k-1


def tracking_error(sim: Simulation, x: NDArray[np.float64]) -> float:
    """|x ⊖ x_d| with x_d the nadir-pointing reference: attitude (rad) and rate (rad/s) parts.

    The reference shares x's position and velocity, so only attitude and rate contribute; this
    is the deviation that the planner's penalty P(u) = max(0, |x - x_d| - eps) weighs.
    """
    return float(np.linalg.norm(state_difference(x, sim.controller.reference(x))))


@dataclass
class _Clock:
    """Wall time per frame of each part of the loop, in milliseconds."""

    perception: list[float] = field(default_factory=list)
    fdi: list[float] = field(default_factory=list)
    planning: list[float] = field(default_factory=list)
    control: list[float] = field(default_factory=list)
    dynamics: list[float] = field(default_factory=list)

    def medians(self) -> dict[str, float]:
        return {k: float(np.median(v)) if v else 0.0 for k, v in vars(self).items()}


def run_episode(
    sim: Simulation,
    *,
    method: str = "none",
    seed: int | None = None,
    progress: bool | None = None,
    on_fdi_step: Callable[[FdiStepInput], None] | None = None,
) -> EpisodeResult:
    """Fly the scenario's closed loop for its duration; `seed` overrides the scenario's.

    `on_fdi_step`, if given, is called at every FDI step, whatever the method, with what the
    FDI receives there.

    Every random draw comes from generators seeded here from one seed (numpy for the process
    noise and the initial estimate, the C++ Rng for detection, fault draws and image effects), so
    a seed gives the same numbers on every run. `progress=None` shows a bar on a terminal only.
    """
    if method not in METHODS:
        raise CffdiError(f"method must be one of {METHODS}, got {method!r}")
    seed = sim.scenario.seed if seed is None else int(seed)
    if seed < 0:
        raise CffdiError(f"seed must be >= 0, got {seed}")
    streams = np.random.SeedSequence(seed).generate_state(5)
    rng = np.random.default_rng(streams[0])
    sensor_rng = Rng(int(streams[1]))
    fault_rng = Rng(int(streams[2]))
    diagnoser = None if method == "none" else EpisodeDiagnoser(sim, method, int(streams[3]))
    control = ActiveControl(sim, method, int(streams[4])) if method in ACTIVE_METHODS else None
    perturbation = Perturbation(np.zeros(3), 0.0, False)
    healthy = sample_fault_scenario(FaultKind.none, 0.0, sim.camera, sim.healthy_window, fault_rng)
    fault: FaultScenario | None = None

    pipeline = sim.make_pipeline()
    x = sim.initial_state.copy()
    sigma0 = _initial_sigma(sim)
    pipeline.initialize(state_plus(x, rng.normal(0.0, sigma0)), np.diag(sigma0**2))

    rows = np.full((sim.frame_count, len(COLUMNS)), np.nan)
    clock = _Clock()
    torque = np.zeros(3)
    mean_torque = np.zeros(3)
    belief = (pipeline.estimate.copy(), pipeline.covariance.copy(), 0, 0.0, 0, None)
    disable = None if progress is None else not progress
    for k in tqdm(range(sim.frame_count), desc="episode", unit="frame", disable=disable):
        t = k * sim.steps_per_frame * sim.dynamics_dt_s
        active = sim.fault_active(t)
        if active and fault is None:
            fault = sample_fault_scenario(
                sim.fault_kind,
                sim.fault_severity,
                sim.camera,
                sim.healthy_window,
                fault_rng,
                sim.fault_variant,
            )
        scenario_now = fault if active and fault is not None else healthy
        result, ms = perceive(sim, pipeline, x, scenario_now, t, sensor_rng)
        clock.perception.append(ms)
        diagnosis = None
        fdi_step = t >= sim.scenario.fdi.start_s - 1e-9 and len(result.reliability) > 0
        if diagnoser is not None and fdi_step:
            t0 = time.perf_counter()
            diagnosis = diagnoser.step(
                belief[0],
                belief[1],
                mean_torque,
                np.asarray(result.reliability),
                belief[2],
                int(result.update),
                clutter_density_per_px2=belief[3],
                frames_since_correction=belief[4],
                error_covariance=belief[5],
            )
            clock.fdi.append(1e3 * (time.perf_counter() - t0))
        if on_fdi_step is not None and fdi_step:
            on_fdi_step(
                FdiStepInput(
                    t,
                    belief[0].copy(),
                    belief[1].copy(),
                    mean_torque.copy(),
                    np.array(result.reliability, dtype=np.float64),
                    active,
                    belief[2],
                    belief[3],
                    belief[4],
                    None if belief[5] is None else belief[5].copy(),
                )
            )
        error_covariance = np.asarray(result.error_covariance)
        if control is not None and diagnoser is not None and diagnosis is not None:
            perturbation = control.choose(
                diagnoser.core,
                diagnosis,
                np.asarray(result.estimate),
                np.asarray(result.covariance),
                pipeline.consecutive_rejections,
                pipeline.clutter_density_per_px2,
                pipeline.frames_since_correction,
                error_covariance,
            )
            if perturbation.probing:
                clock.planning.append(perturbation.planning_ms)
        rows[k] = _row(sim, t, x, result, torque, perturbation.torque, active, diagnoser, diagnosis)
        belief = (
            np.asarray(result.estimate),
            np.asarray(result.covariance),
            pipeline.consecutive_rejections,
            pipeline.clutter_density_per_px2,
            pipeline.frames_since_correction,
            error_covariance,
        )
        if k + 1 < sim.frame_count:
            x, torque, mean_torque = _fly_one_frame(
                sim, pipeline, x, scenario_now, active, perturbation.torque, rng, clock
            )

    result = EpisodeResult(columns=list(COLUMNS), rows=rows, summary={})
    result.summary = _summary(sim, method, seed, result, clock)
    return result


def _initial_sigma(sim: Simulation) -> NDArray[np.float64]:
    """Standard deviations of the EKF's initial error [p, v, θ, ω]."""
    per = sim.scenario.perception
    return np.repeat(
        [
            max(per.initial_position_sigma_m, 1e-6),
            1e-3,
            max(np.radians(per.initial_attitude_sigma_deg), 1e-9),
            1e-4,
        ],
        3,
    )


def _fly_one_frame(
    sim: Simulation,
    pipeline: Any,
    x: NDArray[np.float64],
    fault: FaultScenario,
    active: bool,
    perturbation: NDArray[np.float64],
    rng: np.random.Generator,
    clock: _Clock,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Integrate to the next frame; the controller runs at the dynamics rate on the estimate,
    and an active method's perturbation is added to its torque before the wheels saturate it.

    Returns the state, the last torque and the mean torque over the frame (the u of do(u)).
    """
    dt = sim.dynamics_dt_s
    inertia = sim.dynamics.spacecraft.inertia_kg_m2
    t_control = t_dynamics = 0.0
    torque = np.zeros(3)
    applied = np.zeros(3)
    for _ in range(sim.steps_per_frame):
        t0 = time.perf_counter()
        torque = sim.controller.torque(pipeline.estimate)  # saturated by the wheels model
        if perturbation.any():
            torque = sim.dynamics.saturate(torque + perturbation)
        t1 = time.perf_counter()
        disturbance = (
            dynamic_scene_torque(fault, x[10:13], torque, inertia) if active else np.zeros(3)
        )
        x = sim.dynamics.step(x, torque, dt, rng.normal(0.0, sim.process_noise_sigma), disturbance)
        pipeline.predict(torque, dt)
        applied += torque / sim.steps_per_frame
        t2 = time.perf_counter()
        t_control += t1 - t0
        t_dynamics += t2 - t1
    clock.control.append(1e3 * t_control)
    clock.dynamics.append(1e3 * t_dynamics)
    return x, torque, applied


def _row(
    sim: Simulation,
    t: float,
    x: NDArray[np.float64],
    result: FrameResult,
    torque: NDArray[np.float64],
    perturbation: NDArray[np.float64],
    active: bool,
    diagnoser: EpisodeDiagnoser | None,
    diagnosis: DiagnosisStep | None,
) -> NDArray[np.float64]:
    est = np.asarray(result.estimate)
    fdi = (
        [np.nan] * 7
        if diagnoser is None or diagnosis is None
        else [
            float(diagnosis.declared),
            int(diagnoser.isolated_kind(diagnosis)),
            *diagnosis.weights[:3],
            diagnosis.max_log_likelihood_ratio,
            diagnosis.ei,
        ]
    )
    s = np.asarray(result.statistics) if len(result.statistics) else np.full(6, np.nan)
    r = np.asarray(result.reliability) if len(result.reliability) else np.full(6, np.nan)
    return np.array(
        [
            t,
            *x,
            *est,
            *torque,
            *perturbation,
            float(active),
            result.detections,
            result.associated,
            len(result.pose.inliers),
            int(result.pose.status),
            int(result.update),
            float(np.linalg.norm(est[0:3] - x[0:3])),
            float(np.degrees(quat_angle_between(est[6:10], x[6:10]))),
            float(np.degrees(NadirPointingController.pointing_error(x))),
            tracking_error(sim, x),
            *s[:6],
            *r[:6],
            *fdi,
        ]
    )


def _rms(values: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def _summary(
    sim: Simulation, method: str, seed: int, result: EpisodeResult, clock: _Clock
) -> dict[str, Any]:
    scenario = sim.scenario
    fault = scenario.fault
    pointing = result.column("pointing_error_deg")
    ranges = np.linalg.norm(result.rows[:, 1:4], axis=1)
    r = result.reliability()
    has_fault = fault.kind != "none"
    perturbed = [result.columns.index(f"perturbation_{a}_nm") for a in "xyz"]
    return {
        "scenario": scenario.name,
        "method": method,
        "seed": seed,
        "mode": scenario.mode,
        "true_fault": fault_name(sim.fault_kind),
        "severity": fault.severity if has_fault else "none",
        "severity_level": sim.fault_severity if has_fault else 0.0,
        "fault_onset_s": fault.onset_s if has_fault else None,
        "duration_s": float(result.column("t_s")[-1]),
        "frames": int(result.rows.shape[0]),
        "pnp_success_rate": float(np.mean(result.column("pose_status") == int(PoseStatus.ok))),
        "position_error_rms_m": _rms(result.column("position_error_m")),
        "attitude_error_rms_deg": _rms(result.column("attitude_error_deg")),
        "mean_range_m": float(np.mean(ranges)),
        "tracking_error_rms": _rms(result.column("tracking_error")),
        "tracking_error_max": float(np.max(result.column("tracking_error"))),
        "perturbed_share": float(np.mean(np.any(result.rows[:, perturbed] != 0.0, axis=1))),
        "pointing_error_rms_deg": _rms(pointing),
        "pointing_error_max_deg": float(np.max(pointing)),
        "reliability_mean": {t: float(np.nanmean(r[:, j])) for j, t in enumerate(TESTS)},
        **_fdi_summary(sim, method, result),
        "step_time_ms": clock.medians(),
    }


def _fdi_summary(sim: Simulation, method: str, result: EpisodeResult) -> dict[str, Any]:
    """detected_at_s, isolated_at_s, isolated_fault, final_weights and mean_ei."""
    if method == "none":
        return {}
    t = result.column("t_s")
    isolated = result.column("isolated")
    steps = ~np.isnan(isolated)
    if not np.any(steps):
        raise CffdiError("the episode ended before the first FDI step")
    t, isolated = t[steps], isolated[steps].astype(int)
    detected = result.column("fdi_detected")[steps] > 0.5
    truth = int(sim.fault_kind)
    wrong = np.flatnonzero(isolated != truth)
    if wrong.size == 0:
        isolated_at = float(t[0])
    elif wrong[-1] + 1 < t.size:
        isolated_at = float(t[wrong[-1] + 1])
    else:
        isolated_at = None
    weights = result.rows[steps][-1, [result.columns.index(f"w{j}") for j in range(1, 4)]]
    names = [fault_name(k) for k in FAULT_KINDS[1:]]
    ei = result.column("ei")[steps]
    return {
        "detected_at_s": float(t[np.argmax(detected)]) if np.any(detected) else None,
        "isolated_at_s": isolated_at,
        "isolated_fault": fault_name(FaultKind(int(isolated[-1]))),
        "final_weights": {n: float(w) for n, w in zip(names, weights, strict=True)},
        "mean_ei": float(np.nanmean(ei)) if np.any(~np.isnan(ei)) else None,
    }
