"""Reliability-test distributions p(r | x, do(δ_j)) for a given state, drawn on the geometric
perception model: the data of the paper's Fig. 3, showing that the distributions change with
the scene and the motion even under one fault.

Each draw takes a fresh randomised fault scenario (faults.h), forms the two frames of the
window (the state and its one-frame propagation; under δ1 both carry the scene's spin about the
optical axis), detects on both with the fast visibility approximation of frontend.h, and
evaluates the registry's tests with the true states as the estimates.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    FaultKind,
    FrameRecord,
    Rng,
    detect_geometric,
    sample_fault_scenario,
)
from cffdi.simulation import Simulation

FAULT_KINDS = (
    FaultKind.none,
    FaultKind.dynamic_scene,
    FaultKind.sensor_damage,
    FaultKind.visually_deprived,
)


def _frame(
    sim: Simulation, x: NDArray[np.float64], fault: object, rng: Rng, time_s: float
) -> FrameRecord:
    det = detect_geometric(
        sim.landmark_map,
        sim.camera,
        x,
        sim.sun_direction,
        sim.pipeline_config.detection,
        fault,
        rng,
    )
    return FrameRecord(time_s=time_s, estimate=x, pixels=det.pixels, landmarks=det.truth_landmark)


def sample_reliability(
    sim: Simulation,
    state: NDArray[np.float64],
    kind: FaultKind,
    severity: float,
    samples: int,
    seed: int,
) -> NDArray[np.float64]:
    """`samples` draws (samples x D) of the normalised tests at `state` under fault `kind`."""
    rng = Rng(seed)
    registry = sim.make_pipeline().registry
    frame_dt = sim.steps_per_frame * sim.dynamics_dt_s
    out = np.empty((samples, registry.size))
    for i in range(samples):
        fault = sample_fault_scenario(kind, severity, sim.camera, sim.healthy_window, rng)
        x0 = np.array(state, dtype=np.float64)
        x0[12] += fault.spin_rate_rad_s  # zero unless δ1: the scene's spin about +z_C
        x1 = x0
        for _ in range(sim.steps_per_frame):
            x1 = sim.dynamics.step(x1, np.zeros(3), sim.dynamics_dt_s)
        window = [_frame(sim, x0, fault, rng, 0.0), _frame(sim, x1, fault, rng, frame_dt)]
        out[i] = registry.evaluate(window, sim.landmark_map, sim.camera)
    return out


def fault_distributions(
    sim: Simulation, state: NDArray[np.float64], severity: float, samples: int, seed: int
) -> dict[str, NDArray[np.float64]]:
    """The draws under δ0..δ3, keyed by the faults' summary.json names."""
    from cffdi._core import fault_name

    return {
        fault_name(kind): sample_reliability(sim, state, kind, severity, samples, seed + j)
        for j, kind in enumerate(FAULT_KINDS)
    }
