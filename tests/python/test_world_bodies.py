"""The non-convex test bodies, the shape files shipped with them, and their scenarios."""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import trimesh

from cffdi.errors import ShapeModelError
from cffdi.scenario import load_scenario, validate_file
from cffdi.world import ShapeModel, generate_contact_binary, generate_pitted_body, load_shape

REPO = Path(__file__).resolve().parents[2]
SHAPES = REPO / "scenarios" / "shapes"
BODY_SCENARIOS = sorted((REPO / "scenarios" / "bodies").glob("*.toml"))

#: sha256 of 25143ITOKAWA.TAB as the PDS distributes it (scenarios/shapes/README.md).
ITOKAWA_SHA256 = "2d3744cc13c0007db70eb28734ec9b40678e155fb1cb5f7949ee375fef6b5557"


@pytest.fixture(scope="module")
def binary() -> ShapeModel:
    return generate_contact_binary(seed=2, subdivisions=4, craters=8, boulders=8)


@pytest.fixture(scope="module")
def pitted() -> ShapeModel:
    return generate_pitted_body(seed=2, subdivisions=4, craters=8, boulders=8)


def make_bodies() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_bodies", SHAPES / "make_bodies.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def hull_depth(mesh: trimesh.Trimesh) -> float:
    """Largest distance from a vertex in to the convex hull's surface: how deep it is dug."""
    hull = mesh.convex_hull
    offsets = np.einsum("ij,ij->i", hull.face_normals, hull.triangles[:, 0])
    inside = offsets[None, :] - mesh.vertices @ hull.face_normals.T
    return float(inside.min(axis=1).max())


@pytest.mark.parametrize("which", ["binary", "pitted"])
def test_bodies_are_closed_solids_of_the_requested_size(which, request):
    shape: ShapeModel = request.getfixturevalue(which)
    mesh = shape.mesh
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    assert mesh.euler_number == 2
    assert shape.repair is None  # generated, not loaded
    assert shape.long_axis_m == pytest.approx(450.0, rel=1e-3)
    np.testing.assert_allclose(mesh.center_mass, 0.0, atol=1e-9 * shape.long_axis_m)
    inertia = np.asarray(mesh.moment_inertia)
    assert inertia[0, 0] < inertia[1, 1] <= inertia[2, 2]


@pytest.mark.parametrize("which", ["binary", "pitted"])
def test_bodies_do_not_intersect_themselves(which, request):
    # Just off every face, outward is outside and inward is inside; a fold would break both.
    mesh = request.getfixturevalue(which).mesh
    centres, normals = mesh.triangles_center, mesh.face_normals
    assert not mesh.contains(centres + 0.05 * normals).any()
    assert mesh.contains(centres - 0.05 * normals).all()


def test_contact_binary_has_two_lobes_and_a_narrow_neck(binary):
    v = binary.mesh.vertices
    edges = np.linspace(v[:, 0].min(), v[:, 0].max(), 41)
    which = np.digitize(v[:, 0], edges[1:-1])
    width = np.array([np.abs(v[which == i, 1:]).max() for i in range(40)])
    inner = width[4:-4]
    neck = int(np.argmin(inner))
    lobes = inner[:neck].max(), inner[neck + 1 :].max()
    assert inner[neck] < 0.45 * min(lobes)  # a neck, not a waist
    assert max(lobes) > 1.1 * min(lobes)  # unequal lobes
    assert hull_depth(binary.mesh) > 40.0


def test_pitted_body_has_deep_pits(pitted):
    mesh = pitted.mesh
    assert hull_depth(mesh) > 35.0
    assert mesh.convex_hull.volume > 1.04 * mesh.volume


@pytest.mark.parametrize("generate", [generate_contact_binary, generate_pitted_body])
def test_bodies_are_deterministic(generate):
    a = generate(seed=4, subdivisions=3, craters=4, boulders=4)
    b = generate(seed=4, subdivisions=3, craters=4, boulders=4)
    c = generate(seed=5, subdivisions=3, craters=4, boulders=4)
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    assert np.max(np.abs(a.mesh.vertices - c.mesh.vertices)) > 1.0


@pytest.mark.parametrize(
    ("generate", "kwargs", "name"),
    [
        (generate_contact_binary, {"subdivisions": 9}, "subdivisions"),
        (generate_contact_binary, {"long_axis_m": -4.0}, "long_axis_m"),
        (generate_contact_binary, {"craters": -1}, "craters"),
        (generate_pitted_body, {"pits": 30}, "pits"),
        (generate_pitted_body, {"seed": 1.5}, "seed"),
        (generate_pitted_body, {"bulk_density_kg_m3": 0.0}, "bulk_density_kg_m3"),
    ],
)
def test_bodies_reject_bad_arguments(generate, kwargs, name):
    with pytest.raises(ShapeModelError, match=name):
        generate(**kwargs)


@pytest.mark.parametrize("name", ["contact_binary.obj", "pitted.obj"])
def test_shipped_bodies_are_what_the_script_makes(name):
    assert (SHAPES / name).read_bytes() == make_bodies().body_bytes(name)


def test_another_seed_makes_other_bodies_that_load(tmp_path):
    script = make_bodies()
    assert script.main(["--seed", "3", "--out", str(tmp_path / "bodies")]) == 0
    for name in script.BODIES:
        made = (tmp_path / "bodies" / name).read_bytes()
        assert made != (SHAPES / name).read_bytes()
        assert b"seed=3," in made.splitlines()[1]
        assert load_shape(tmp_path / "bodies" / name).mesh.is_watertight
    with pytest.raises(SystemExit):
        script.main(["--seed", "-1", "--out", str(tmp_path)])


def test_published_itokawa_is_kept_as_released_and_loads():
    path = SHAPES / "25143itokawa.obj"
    assert hashlib.sha256(path.read_bytes()).hexdigest() == ITOKAWA_SHA256
    shape = load_shape(path, scale=821.0, bulk_density_kg_m3=1900.0)
    assert shape.repair is not None
    assert shape.mesh.is_watertight and shape.mesh.is_winding_consistent
    assert shape.long_axis_m == pytest.approx(450.0, rel=1e-3)
    assert len(shape.mesh.faces) == 12192


def test_body_scenarios_are_valid_and_cover_each_case():
    names = set()
    bodies = {"contact_binary", "pitted", "itokawa"}
    cases = {
        "fault_free",
        "case1_dynamic_scene_severe",
        "case2_sensor_damage_severe",
        "case3_visually_deprived_severe",
    }
    assert {p.stem for p in BODY_SCENARIOS} == {f"{b}_{c}" for b in bodies for c in cases}
    for path in BODY_SCENARIOS:
        assert validate_file(path) == [], path
        scenario = load_scenario(path)
        assert scenario.name == path.stem and scenario.mode == "geometric"
        assert Path(scenario.world.shape).parent == SHAPES
        if scenario.fault.kind == "none":
            assert scenario.simulation.duration_s == 10.0
        else:
            assert scenario.fault.severity == "severe"
            assert scenario.fault.onset_s == 2.3
        names.add(scenario.name)
    others = {load_scenario(p).name for p in (REPO / "scenarios").glob("*.toml")}
    assert not names & others
