"""The C++ ray caster (raycast.h) from Python: the truth's landmark visibility against embree
through embreex on the default body, bad arguments, threads, and what the mesh changes for the
counterfactual model on a non-convex body."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import trimesh
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh

from cffdi._core import (
    FaultKind,
    GeometricDetectionConfig,
    MeshRayCaster,
    Rng,
    detect_geometric,
    sample_fault_scenario,
)
from cffdi.errors import CffdiError
from cffdi.sampler import make_sampler
from cffdi.simulation import Simulation, build_simulation
from cffdi.world.sensing import mesh_visibility
from cffdi.world.shape import ShapeModel

ZERO_P = np.zeros((12, 12))
ZERO_U = np.zeros(3)


def _embreex_visibility(
    scene: rtcs.EmbreeScene,
    points: np.ndarray,
    normals: np.ndarray,
    position: np.ndarray,
    sun: np.ndarray,
    offset: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference: rays from each point lifted `offset` along its normal, to the camera (the
    segment) and towards the sun (unbounded), traced by embree's own Python binding."""
    lifted = points + offset * normals
    to_camera = position - lifted
    distance = np.linalg.norm(to_camera, axis=1)
    occluded = scene.run(
        lifted.astype(np.float32),
        (to_camera / distance[:, None]).astype(np.float32),
        query="OCCLUDED",
        dists=distance.astype(np.float32),
    )
    s = (sun / np.linalg.norm(sun)).astype(np.float32)
    shadowed = scene.run(lifted.astype(np.float32), np.tile(s, (len(points), 1)), query="OCCLUDED")
    return occluded != -1, shadowed != -1


@pytest.fixture(scope="module")
def embreex_scene(default_simulation: Simulation) -> rtcs.EmbreeScene:
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, np.asarray(default_simulation.shape.mesh.triangles, np.float32))
    return scene


def _views(sim: Simulation) -> list[tuple[np.ndarray, np.ndarray]]:
    """The scenario's first camera position and sun, then positions and suns all round."""
    rng = np.random.default_rng(12)
    views = [(np.asarray(sim.initial_state[0:3]), sim.sun_direction)]
    for _ in range(6):
        d = rng.normal(size=3)
        views.append((rng.uniform(400.0, 1500.0) * d / np.linalg.norm(d), rng.normal(size=3)))
    return views


def test_truth_visibility_matches_embreex_on_the_default_body(
    default_simulation: Simulation, embreex_scene: rtcs.EmbreeScene
) -> None:
    sim = default_simulation
    lm = sim.landmarks
    offset = 1e-4 * sim.shape.bounding_radius_m
    assert sim.ray_caster.surface_offset_m == pytest.approx(offset, rel=1e-12)
    hidden = 0
    for position, sun in _views(sim):
        occluded, shadowed = _embreex_visibility(
            embreex_scene, lm.points, lm.normals, position, sun, offset
        )
        got = sim.ray_caster.landmark_visibility(lm.points, lm.normals, position, sun)
        np.testing.assert_array_equal(got.occluded, occluded)
        np.testing.assert_array_equal(got.shadowed, shadowed)
        hidden += int(
            (occluded & (np.einsum("ij,ij->i", lm.normals, position - lm.points) > 0)).sum()
        )
    # Some of the hidden landmarks face the camera: the body's concavities are in the test.
    assert hidden > 0
    # What the truth's detection receives.
    first = mesh_visibility(sim, sim.initial_state)
    occluded, shadowed = _embreex_visibility(
        embreex_scene, lm.points, lm.normals, sim.initial_state[0:3], sim.sun_direction, offset
    )
    np.testing.assert_array_equal(first.occluded, occluded)
    np.testing.assert_array_equal(first.shadowed, shadowed)


def test_the_simulation_builds_its_caster_once(default_simulation: Simulation) -> None:
    sim = default_simulation
    caster = sim.ray_caster
    assert caster is sim.ray_caster
    assert caster.face_count == len(sim.shape.mesh.faces)
    assert caster.vertex_count == len(sim.shape.mesh.vertices)
    assert caster.bounding_radius_m == pytest.approx(sim.shape.bounding_radius_m)
    assert make_sampler(sim, 1.0, 5).caster is caster
    assert make_sampler(sim, 1.0, 5, mesh=False).caster is None


def test_occlusion_rays_on_a_box() -> None:
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    caster = MeshRayCaster(box.vertices, box.faces)
    origins = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 3.0], [0.0, 0.0, 3.0], [3.0, 3.0, 3.0]])
    directions = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    hit = caster.occluded(origins, directions, [1.9, 2.1, np.inf, np.inf])
    assert hit.dtype == np.bool_
    np.testing.assert_array_equal(hit, [False, True, False, False])
    assert "faces=12" in repr(caster)


def test_bad_arguments_name_themselves() -> None:
    box = trimesh.creation.box()
    v, f = box.vertices, box.faces
    with pytest.raises(CffdiError, match=r"'vertices'.*shape"):
        MeshRayCaster(v[:, :2], f)
    with pytest.raises(CffdiError, match=r"'faces'.*integer"):
        MeshRayCaster(v, f.astype(np.float64))
    with pytest.raises(CffdiError, match="face 3 has vertex index 8"):
        bad = f.copy()
        bad[3, 1] = 8
        MeshRayCaster(v, bad)
    with pytest.raises(CffdiError, match=r"'vertices'.*NaN"):
        MeshRayCaster(np.where(v > 0.4, np.nan, v), f)
    with pytest.raises(CffdiError, match="no faces"):
        MeshRayCaster(v, np.zeros((0, 3), np.int64))
    with pytest.raises(CffdiError, match="surface_offset_m"):
        MeshRayCaster(v, f, surface_offset_m=-1.0)

    caster = MeshRayCaster(v, f)
    o = np.zeros((2, 3)) + 3.0
    d = np.tile([0.0, 0.0, -1.0], (2, 1))
    with pytest.raises(CffdiError, match=r"'directions'.*\(2, 3\)"):
        caster.occluded(o, d[:1], [1.0, 1.0])
    with pytest.raises(CffdiError, match="'tfar'"):
        caster.occluded(o, d, [1.0])
    with pytest.raises(CffdiError, match=r"'tfar'.*>= 0"):
        caster.occluded(o, d, [1.0, -1.0])
    with pytest.raises(CffdiError, match="'tfar'"):
        caster.occluded(o, d, [1.0, np.nan])
    with pytest.raises(CffdiError, match="direction 1 is zero"):
        caster.occluded(o, np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]), [1.0, 1.0])

    points = np.array([[0.0, 0.0, 0.5]])
    up = np.array([[0.0, 0.0, 1.0]])
    with pytest.raises(CffdiError, match="'normals'"):
        caster.landmark_visibility(points, np.zeros((2, 3)), [0, 0, 5], [0, 0, 1])
    with pytest.raises(CffdiError, match="unit vector"):
        caster.landmark_visibility(points, 2.0 * up, [0, 0, 5], [0, 0, 1])
    with pytest.raises(CffdiError, match="'camera_position'"):
        caster.landmark_visibility(points, up, [0, 5], [0, 0, 1])
    with pytest.raises(CffdiError, match="sun_direction"):
        caster.landmark_visibility(points, up, [0, 0, 5], [0, 0, 0])


def test_queries_from_threads_agree(default_simulation: Simulation) -> None:
    sim = default_simulation
    lm = sim.landmarks
    views = _views(sim)
    expected = [sim.ray_caster.landmark_visibility(lm.points, lm.normals, p, s) for p, s in views]
    mismatches: list[int] = []

    def work(offset: int) -> None:
        for k in range(20):
            j = (k + offset) % len(views)
            v = sim.ray_caster.landmark_visibility(lm.points, lm.normals, *views[j])
            if not (
                np.array_equal(v.occluded, expected[j].occluded)
                and np.array_equal(v.shadowed, expected[j].shadowed)
            ):
                mismatches.append(j)

    threads = [threading.Thread(target=work, args=(t,)) for t in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert mismatches == []


@pytest.fixture(scope="module")
def contact_binary(default_simulation: Simulation) -> Simulation:
    """Two 150 m lobes with a 30 m gap along the sun line: the lobe nearer the sun shadows the
    other's inner side, and from the terminator orbit each hides part of the other."""
    lobes = [trimesh.creation.icosphere(subdivisions=4, radius=150.0) for _ in range(2)]
    lobes[0].apply_translation([-165.0, 0.0, 0.0])
    lobes[1].apply_translation([165.0, 0.0, 0.0])
    shape = ShapeModel(trimesh.util.concatenate(lobes), 2000.0, "contact binary")
    scenario = default_simulation.scenario
    return build_simulation(scenario, shape=shape)


def test_mesh_brings_the_predicted_feature_count_to_what_the_truth_sees(
    contact_binary: Simulation,
) -> None:
    sim = contact_binary
    c1 = sim.reliability_config.scales[0]
    det = sim.pipeline_config.detection
    noiseless = GeometricDetectionConfig(
        pixel_noise_px=0.0,
        max_view_angle_rad=det.max_view_angle_rad,
        gain=det.gain,
        blur_scale_px=det.blur_scale_px,
    )
    x = np.asarray(sim.initial_state)
    # The truth at frame k: one frame of free flight from the belief's mean.
    x_next = x
    for _ in range(sim.steps_per_frame):
        x_next = sim.dynamics.step(x_next, ZERO_U, sim.dynamics_dt_s)
    healthy = sample_fault_scenario(FaultKind.none, 1.0, sim.camera, sim.healthy_window, Rng(0))
    seen = len(
        detect_geometric(
            sim.landmark_map,
            sim.camera,
            x_next,
            sim.sun_direction,
            noiseless,
            healthy,
            Rng(0),
            visibility=mesh_visibility(sim, x_next),
        )
    )

    def predicted(mesh: bool) -> np.ndarray:
        r = make_sampler(sim, 1.0, 30, mesh=mesh).sample(
            x, ZERO_P, ZERO_U, FaultKind.none, sim.sun_direction, Rng(1)
        )
        return c1 * np.arctanh(1.0 - r[:, 0])  # r1 = 1 - tanh(s1 / c1)

    assert seen >= 8
    assert np.abs(predicted(True) - seen).max() <= 2.0
    assert predicted(False).min() > seen + 10
