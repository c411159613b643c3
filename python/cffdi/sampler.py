"""The scenario's counterfactual sampler (counterfactual.h), the model p(r | do(u), do(δ_j))
that the FDI weighs the observed tests against: one factory, so the diagnosis, the
calibration, the Fig. 3 distributions and the benchmarks all sample the same model.
"""

from __future__ import annotations

from cffdi._core import CounterfactualConfig, CounterfactualSampler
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
    and the shape model's ray caster (``mesh=False``: detection.h's fast approximation).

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


__all__ = ["FAULT_KINDS", "diagnosis_sampler", "make_sampler"]
