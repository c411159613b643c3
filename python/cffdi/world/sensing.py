"""The camera side of a frame: what the perception pipeline receives in each truth mode.

Geometric mode: the paper's image formation, the C++ detection model on the truth state with
the mesh's occlusion and cast shadows (detection.h). Image mode: a rendered exposure (with the
motion blur the state's motion makes), sensor noise and the fault's image effects
(image_effects.h), then OpenCV's corners inside the pipeline (corners.h).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    FaultScenario,
    FrameResult,
    MeshVisibility,
    PerceptionPipeline,
    Rng,
    apply_image_effects,
    detect_geometric,
)
from cffdi.world.exposure import render_exposure

if TYPE_CHECKING:  # simulation.py is built from the world: importing it back would be a cycle
    from cffdi.simulation import Simulation


def mesh_visibility(sim: Simulation, x: NDArray[np.float64]) -> MeshVisibility:
    """Occlusion and cast shadows of every landmark, by ray casting on the shape model."""
    lm = sim.landmarks
    return sim.ray_caster.landmark_visibility(lm.points, lm.normals, x[0:3], sim.sun_direction)


def camera_image(
    sim: Simulation, x: NDArray[np.float64], fault: FaultScenario, rng: Rng
) -> NDArray[np.uint8]:
    """The 8-bit image the camera delivers at truth state x under `fault`."""
    frame = render_exposure(
        sim.renderer,
        x,
        sim.sun_direction,
        sim.camera.exposure_s,
        gain=sim.scenario.camera.gain,
        camera=sim.camera,
    )
    return apply_image_effects(frame.image, fault, sim.image_noise, rng)


def perceive(
    sim: Simulation,
    pipeline: PerceptionPipeline,
    x: NDArray[np.float64],
    fault: FaultScenario,
    time_s: float,
    rng: Rng,
) -> tuple[FrameResult, float]:
    """Run one frame of the scenario's mode; returns the result and the pipeline's time (ms).

    The time counts the perception system only (detection in image mode, association, PnP,
    refinement, EKF update, reliability tests), not the simulation of the world.
    """
    if sim.scenario.mode == "image":
        image = camera_image(sim, x, fault, rng)
        t0 = time.perf_counter()
        result = pipeline.process_image(image, time_s)
    else:
        detections = detect_geometric(
            sim.landmark_map,
            sim.camera,
            x,
            sim.sun_direction,
            sim.pipeline_config.detection,
            fault,
            rng,
            visibility=mesh_visibility(sim, x),
        )
        t0 = time.perf_counter()
        result = pipeline.process(detections.pixels, time_s)
    return result, 1e3 * (time.perf_counter() - t0)
