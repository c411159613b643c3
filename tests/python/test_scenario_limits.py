"""Settings that cannot work are refused by name: a fault that never starts, a map too small
for the pose, an orbit inside or too far from the body, and the upper bounds that keep a run
finite."""

from __future__ import annotations

import re

import pytest
import trimesh

from cffdi.errors import ScenarioError, ShapeModelError
from cffdi.scenario import Scenario, scenario_from_dict, schema_markdown
from cffdi.scenario.schema import iter_sections, iter_specs
from cffdi.simulation import build_simulation
from cffdi.world.shape import load_shape


def problems_of(data: dict) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    return str(info.value).splitlines()[1:]


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        (
            {"fault": {"kind": "dynamic_scene", "onset_s": 50.0}},
            "fault.onset_s: 50 s is not before the end of the episode, simulation.duration_s = 10",
        ),
        (
            {"fault": {"kind": "sensor_damage", "onset_s": 6.0}, "simulation": {"duration_s": 6.0}},
            "fault.onset_s: 6 s is not before the end of the episode",
        ),
        (
            {"world": {"landmarks": 4}},
            "perception.min_inliers: 6 inliers cannot come from world.landmarks = 4",
        ),
        (
            {"perception": {"min_inliers": 1000}},
            "perception.min_inliers: 1000 inliers cannot come from world.landmarks = 400",
        ),
        ({"orbit": {"radius_m": 1e9}}, "orbit.radius_m: 1e+09 m is too far: the 450 m body"),
        ({"fdi": {"samples": 1000000}}, "fdi.samples: must be in [2, 1000], got 1000000"),
        ({"world": {"craters": 10000000}}, "world.craters: must be in [0, 1000], got 10000000"),
        ({"world": {"boulders": 5000}}, "world.boulders: must be in [0, 2000], got 5000"),
        (
            {"perception": {"ransac_iterations": 10**6}},
            "perception.ransac_iterations: must be in [1, 10000]",
        ),
        ({"camera": {"width": 8192}}, "camera.width: must be in [64, 4096], got 8192"),
        (
            {"simulation": {"duration_s": 1e6}},
            "simulation.duration_s: 1e+06 s is 5e+07 steps of simulation.dynamics_dt_s = 0.02 s",
        ),
        ({"world": {"equivalent_diameter_m": 1e100}}, "world.equivalent_diameter_m: must be in"),
    ],
)
def test_a_setting_that_cannot_work_is_named(data: dict, expected: str) -> None:
    lines = problems_of(data)
    assert len(lines) == 1, lines
    assert lines[0].startswith(expected), lines[0]


def test_a_fault_free_episode_takes_any_onset() -> None:
    assert scenario_from_dict({"fault": {"kind": "none", "onset_s": 50.0}}).fault.onset_s == 50.0


def test_every_upper_bound_of_a_finite_run_says_why_in_the_docs() -> None:
    docs = schema_markdown()
    limited = [
        (f"{name}.{key}", spec)
        for name, cls, _doc in iter_sections(Scenario)
        for key, spec in iter_specs(cls)
        if spec.limit
    ]
    keys = {key for key, _spec in limited}
    assert {"fdi.samples", "world.craters", "camera.width", "perception.ransac_iterations"} <= keys
    for key, spec in limited:
        row = next(line for line in docs.splitlines() if line.startswith(f"| `{key}` |"))
        assert f"Upper bound: {spec.limit}" in row


@pytest.fixture(scope="module")
def big_sphere(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("shape") / "big.obj"
    trimesh.creation.icosphere(subdivisions=2, radius=2000.0).export(path)
    return str(path)


def test_an_orbit_inside_a_loaded_mesh_is_refused_by_its_extent(big_sphere) -> None:
    # world.long_axis_m (450 m) says nothing about a shape file: the mesh reaches 2000 m.
    scenario = scenario_from_dict({"world": {"shape": big_sphere}})
    with pytest.raises(
        ScenarioError, match=r"orbit\.radius_m: 1000 m is inside the body: its"
    ) as e:
        build_simulation(scenario)
    assert f"(world.shape = {big_sphere})" in str(e.value)
    far = scenario.with_overrides({"orbit.radius_m": 3000.0})
    assert build_simulation(far).shape.bounding_radius_m == pytest.approx(2000.0)


def test_an_orbit_radiation_pressure_would_blow_away_is_refused() -> None:
    # The default body balances the default spacecraft's pressure out to about 3.9 km.
    scenario = scenario_from_dict({"orbit": {"radius_m": 4500.0}})
    with pytest.raises(ScenarioError, match="4500 m is too far for a terminator orbit"):
        build_simulation(scenario)
    calm = scenario.with_overrides({"spacecraft.srp_area_m2": 0.0})
    assert build_simulation(calm).scenario.orbit.radius_m == 4500.0


def test_a_shape_scaled_out_of_any_body_is_refused(tmp_path) -> None:
    path = tmp_path / "sphere.obj"
    trimesh.creation.icosphere(subdivisions=2, radius=200.0).export(path)
    for scale in (1e-200, 1e60):
        with pytest.raises(ShapeModelError, match=re.escape(f"at scale {scale:g} its vertices")):
            load_shape(path, scale=scale)
    huge = tmp_path / "huge.obj"
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=1e150)
    sphere.export(huge)
    with pytest.raises(ShapeModelError, match="coordinates reach 1e\\+150 file units"):
        load_shape(huge)
