"""Reliability-test distributions p(r | x, do(δ_j)) for a given state, drawn on the geometric
perception model: the data of the paper's Fig. 3, showing that the distributions change with
the scene and the motion even under one fault.

The draws come from the C++ counterfactual sampler (counterfactual.h) with a point belief at
the given state and no control input: each draw takes a fresh randomised fault scenario
(faults.h), forms the two frames of the window (the state and its one-frame propagation; under
δ1 both carry the scene's spin about the optical axis), detects on both with the shape model's
occlusion and cast shadows (the simulation's ray caster), and evaluates the registry's tests on
the pipeline's estimates (counterfactual.h).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    CounterfactualConfig,
    CounterfactualSampler,
    FaultKind,
    Rng,
    fault_name,
)
from cffdi.scm import fault_hypotheses
from cffdi.simulation import Simulation

# The hypotheses δ_0..δ_M of the SCM's do(δ_j) (scm.py), δ_0 first.
FAULT_KINDS = tuple(fault_hypotheses())


def make_sampler(
    sim: Simulation,
    severity: float | tuple[float, float],
    samples: int,
    *,
    mesh: bool = True,
) -> CounterfactualSampler:
    """The scenario's counterfactual sampler: its map, camera, dynamics, pipeline and tests,
    and the shape model's ray caster (``mesh=False``: frontend.h's fast approximation).

    `severity` is the hypotheses' severity, one value or a (low, high) uniform prior.
    """
    low, high = (severity, severity) if isinstance(severity, float | int) else severity
    config = CounterfactualConfig(
        samples=samples,
        steps_per_frame=sim.steps_per_frame,
        dt=sim.dynamics_dt_s,
        severity_low=float(low),
        severity_high=float(high),
    )
    return CounterfactualSampler(
        sim.landmark_map,
        sim.camera,
        sim.dynamics,
        sim.pipeline_config,
        sim.make_pipeline().registry,
        sim.healthy_window,
        config,
        sim.ray_caster if mesh else None,
    )


def diagnosis_sampler(sim: Simulation) -> CounterfactualSampler:
    """The sampler the FDI uses: the scenario's draws and severity prior (fdi section)."""
    fdi = sim.scenario.fdi
    return make_sampler(sim, tuple(fdi.severity_prior), fdi.samples)


def sample_reliability(
    sim: Simulation,
    state: NDArray[np.float64],
    kind: FaultKind,
    severity: float,
    samples: int,
    seed: int,
) -> NDArray[np.float64]:
    """`samples` draws (samples x D) of the normalised tests at `state` under fault `kind`."""
    sampler = make_sampler(sim, severity, samples)
    return sampler.sample(
        np.asarray(state, dtype=np.float64),
        np.zeros((12, 12)),
        np.zeros(3),
        kind,
        sim.sun_direction,
        Rng(seed),
    )


def fault_distributions(
    sim: Simulation, state: NDArray[np.float64], severity: float, samples: int, seed: int
) -> dict[str, NDArray[np.float64]]:
    """The draws under δ0..δ3, keyed by the faults' summary.json names."""
    sampler = make_sampler(sim, severity, samples)
    x = np.asarray(state, dtype=np.float64)
    return {
        fault_name(kind): sampler.sample(
            x, np.zeros((12, 12)), np.zeros(3), kind, sim.sun_direction, Rng(seed + j)
        )
        for j, kind in enumerate(FAULT_KINDS)
    }
