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

from cffdi._core import FaultKind, Rng, fault_name
from cffdi.sampler import FAULT_KINDS, make_sampler
from cffdi.simulation import Simulation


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
