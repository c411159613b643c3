"""Scenario loading, validation, documentation and round trips (cffdi.scenario)."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import pytest

from cffdi.errors import CffdiError, ScenarioError
from cffdi.scenario import (
    CROSS_CHECKS,
    Scenario,
    load_scenario,
    scenario_from_dict,
    schema_markdown,
    to_toml,
    validate_file,
    with_overrides,
)
from cffdi.scenario.__main__ import main as scenario_main
from cffdi.scenario.schema import config_section, iter_sections, iter_specs, setting
from cffdi.world.render import DEFAULT_GAIN

REPO = Path(__file__).resolve().parents[2]


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def problems_of(data: dict) -> list[str]:
    """The problem lines scenario_from_dict reports (the message minus its header)."""
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    header, *lines = str(info.value).splitlines()
    assert header.startswith("invalid scenario (")
    assert header.endswith(f"({len(lines)} problem{'s' if len(lines) != 1 else ''}):")
    return lines


def all_dotted_keys() -> list[str]:
    keys = [name for name, _spec in iter_specs(Scenario)]
    for section, cls, _doc in iter_sections(Scenario):
        keys += [f"{section}.{name}" for name, _spec in iter_specs(cls)]
    return keys


# --- defaults ----------------------------------------------------------------------------


def test_empty_file_and_empty_dict_give_the_defaults(tmp_path):
    from_file = load_scenario(write(tmp_path / "empty.toml", ""))
    assert from_file == Scenario() == scenario_from_dict({})
    assert from_file.source == (tmp_path / "empty.toml").resolve()
    assert scenario_from_dict({}).source is None


def test_default_values_and_types():
    s = Scenario()
    assert (s.name, s.seed, s.mode) == ("default", 0, "geometric")
    assert s.simulation.dynamics_dt_s == 0.02
    assert s.simulation.camera_rate_hz == 10.0
    assert s.world.shape == "generated"
    assert (s.world.subdivisions, s.world.landmarks) == (6, 400)
    assert s.world.long_axis_m > s.world.equivalent_diameter_m
    assert s.sun.direction == (1.0, 0.0, 0.0)
    assert s.orbit.radius_m == 1000.0 and s.orbit.retrograde is False
    assert (s.camera.width, s.camera.height) == (512, 512)
    assert s.camera.gain == DEFAULT_GAIN  # the renderer's own default
    assert s.spacecraft.inertia_kg_m2 == (0.40, 0.50, 0.30)
    assert s.spacecraft.max_torque_nm == (0.01, 0.01, 0.01)
    assert s.controller.damping_ratio == 0.9
    assert s.noise.process_velocity_m_s == 1e-5
    for name, cls, _doc in iter_sections(Scenario):
        for key, spec in iter_specs(cls):
            value = getattr(getattr(s, name), key)
            expected = {"int": int, "float": float, "bool": bool, "vector": tuple}.get(spec.kind)
            if expected is not None:
                assert type(value) is expected, f"{name}.{key}"


def test_default_toml_is_complete_and_loads_to_the_defaults():
    path = REPO / "scenarios" / "default.toml"
    assert load_scenario(path) == Scenario()
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    written = [k for k in raw if not isinstance(raw[k], dict)]
    written += [f"{t}.{k}" for t, table in raw.items() if isinstance(table, dict) for k in table]
    assert sorted(written) == sorted(all_dotted_keys())
    # Every key carries a comment line.
    lines = path.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        if " = " in line and not line.startswith("#"):
            assert lines[i - 1].startswith("# "), line
    assert path.read_text(encoding="utf-8") == to_toml(), (
        "regenerate with: python -m cffdi.scenario --toml --write scenarios/default.toml"
    )


def test_docs_are_in_sync_with_the_schema():
    committed = (REPO / "docs" / "scenario.md").read_text(encoding="utf-8")
    assert committed == schema_markdown(), (
        "regenerate with: python -m cffdi.scenario --write docs/scenario.md"
    )
    for key in all_dotted_keys():
        assert f"| `{key}` |" in committed
    for check in CROSS_CHECKS:
        assert check.doc in committed
    assert "asteroid frame" in committed and "## Mode" in committed


# --- accepted values ---------------------------------------------------------------------


def test_ints_accepted_for_floats_and_lists_become_float_tuples():
    s = scenario_from_dict(
        {
            "camera": {"fov_deg": 45, "width": 640},
            "spacecraft": {"initial_rate_rad_s": [0, 1, -2], "inertia_kg_m2": (1, 1, 1)},
        }
    )
    assert s.camera.fov_deg == 45.0 and type(s.camera.fov_deg) is float
    assert s.spacecraft.initial_rate_rad_s == (0.0, 1.0, -2.0)
    assert all(type(x) is float for x in s.spacecraft.initial_rate_rad_s)
    assert s.spacecraft.inertia_kg_m2 == (1.0, 1.0, 1.0)


def test_numpy_values_are_accepted_from_scripts():
    np = pytest.importorskip("numpy")
    s = scenario_from_dict(
        {
            "seed": np.int64(5),
            "camera": {"fov_deg": np.float32(45.0)},
            "spacecraft": {"initial_rate_rad_s": np.array([0.0, 0.01, 0.0])},
        }
    )
    assert type(s.seed) is int and s.seed == 5
    assert type(s.camera.fov_deg) is float and s.camera.fov_deg == 45.0
    assert s.spacecraft.initial_rate_rad_s == (0.0, 0.01, 0.0)
    assert all(type(x) is float for x in s.spacecraft.initial_rate_rad_s)


def test_sun_direction_is_normalised():
    s = scenario_from_dict({"sun": {"direction": [3, 0, -4]}})
    assert s.sun.direction == pytest.approx((0.6, 0.0, -0.8), abs=1e-15)
    assert math.hypot(*s.sun.direction) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize(
    ("dt", "rate"), [(0.02, 10.0), (0.02, 50.0), (0.01, 20.0), (0.001, 40.0), (0.025, 8.0)]
)
def test_camera_periods_that_are_whole_steps_are_accepted(dt, rate):
    s = scenario_from_dict({"simulation": {"dynamics_dt_s": dt, "camera_rate_hz": rate}})
    steps = 1.0 / (s.simulation.camera_rate_hz * s.simulation.dynamics_dt_s)
    assert abs(steps - round(steps)) * dt < 1e-9


@pytest.mark.parametrize(("dt", "rate"), [(0.001, 30.0), (0.02, 3.0), (0.02, 10.0001)])
def test_camera_periods_that_are_not_whole_steps_are_rejected(dt, rate):
    (line,) = problems_of({"simulation": {"dynamics_dt_s": dt, "camera_rate_hz": rate}})
    assert line.startswith("simulation.camera_rate_hz: the camera period")


def test_frozen():
    s = Scenario()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.camera.width = 10  # type: ignore[misc]


# --- problems, one kind at a time --------------------------------------------------------


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"camera": {"widht": 640}}, "camera.widht: unknown key; did you mean 'camera.width'?"),
        ({"camra": {}}, "camra: unknown key; did you mean '[camera]'?"),
        ({"camera": {"seed": 1}}, "camera.seed: unknown key; did you mean 'seed' (in the top"),
        ({"width": 1}, "width: unknown key; did you mean 'camera.width' (in [camera])?"),
        ({"zzzz": 1}, "zzzz: unknown key; known keys in the top level: name, seed, mode"),
        ({"source": "x"}, "source: unknown key"),
        ({"seed": True}, "seed: expected an integer, got a boolean (true)"),
        ({"world": {"subdivisions": 6.0}}, "world.subdivisions: expected an integer, got a float"),
        ({"camera": {"gain": "800"}}, 'camera.gain: expected a number, got a string ("800")'),
        ({"camera": {"gain": False}}, "camera.gain: expected a number, got a boolean (false)"),
        ({"orbit": {"retrograde": 1}}, "orbit.retrograde: expected true or false, got an integer"),
        ({"name": 3}, "name: expected a string, got an integer (3)"),
        ({"name": "  "}, "name: must not be empty"),
        ({"seed": {"a": 1}}, "seed: expected an integer, got a table"),
        ({"camera": 5}, "camera: expected a table [camera], got an integer (5)"),
        ({"mode": "imag"}, 'mode: must be one of "geometric", "image"; got "imag" (did you mean'),
        ({"seed": -1}, "seed: must be >= 0, got -1"),
        ({"camera": {"width": 63}}, "camera.width: must be in [64, 4096], got 63"),
        ({"camera": {"height": 4097}}, "camera.height: must be in [64, 4096], got 4097"),
        ({"camera": {"fov_deg": 120}}, "camera.fov_deg: must be in (1, 120), got 120.0"),
        ({"camera": {"fov_deg": 1.0}}, "camera.fov_deg: must be in (1, 120), got 1.0"),
        ({"simulation": {"dynamics_dt_s": 0}}, "simulation.dynamics_dt_s: must be in (0, 1]"),
        ({"simulation": {"dynamics_dt_s": 1.5}}, "simulation.dynamics_dt_s: must be in (0, 1]"),
        ({"world": {"landmarks": 3}}, "world.landmarks: must be in [4, 100000], got 3"),
        ({"spacecraft": {"srp_reflectivity": 2.5}}, "spacecraft.srp_reflectivity: must be in"),
        ({"noise": {"process_rate_rad_s": -1e-9}}, "noise.process_rate_rad_s: must be >= 0"),
        ({"camera": {"exposure_s": math.nan}}, "camera.exposure_s: must be a finite number"),
        ({"orbit": {"radius_m": math.inf}}, "orbit.radius_m: must be a finite number, got inf"),
        ({"sun": {"direction": [1, 0]}}, "sun.direction: expected an array of 3 numbers, got 2"),
        ({"sun": {"direction": 1.0}}, "sun.direction: expected an array of 3 numbers, got a"),
        ({"sun": {"direction": [0, 0, 0]}}, "sun.direction: must be non-zero"),
        ({"sun": {"direction": [1, "x", 0]}}, "sun.direction[1]: expected a number, got a str"),
        ({"spacecraft": {"inertia_kg_m2": [1, 0, 1]}}, "spacecraft.inertia_kg_m2[1]: must be > 0"),
        ({"world": {"shape": "body.txt"}}, "world.shape: a shape file must end in one of .obj"),
        ({"world": {"shape": ""}}, 'world.shape: expected "generated" or a path to a .obj'),
        (
            {"simulation": {"dynamics_dt_s": 0.03}},
            "simulation.camera_rate_hz: the camera period 1/10 Hz = 0.1 s is 3.33333 dynamics",
        ),
        (
            {"simulation": {"camera_rate_hz": 100.0}},
            "simulation.camera_rate_hz: the camera period 1/100 Hz = 0.01 s is 0.5 dynamics",
        ),
        ({"simulation": {"duration_s": 0.01}}, "simulation.duration_s: 0.01 s is shorter than"),
        ({"world": {"long_axis_m": 340}}, "world.long_axis_m: 340 m must exceed world.equiv"),
        ({"orbit": {"radius_m": 225}}, "orbit.radius_m: 225 m is inside the body"),
        ({"fdi": {"severity_prior": [0.8, 0.5]}}, "fdi.severity_prior: [0.8, 0.5] is empty"),
        ({"fdi": {"severity_prior": [0, 0]}}, "fdi.severity_prior: [0, 0] holds no fault"),
        ({"fdi": {"severity_prior": [-0.1, 1]}}, "fdi.severity_prior[0]: must be in [0, 1]"),
        ({"fdi": {"severity_prior": []}}, "fdi.severity_prior: expected an array of 2 numbers"),
        ({"mismatch": {"spin_axis_tilt_deg": 95}}, "mismatch.spin_axis_tilt_deg: must be in"),
        ({"mismatch": {"stuck_jitter_px": -1}}, "mismatch.stuck_jitter_px: must be in [0, 5]"),
        ({"mismatch": {"window_shape": "dim"}}, 'mismatch.window_shape: must be one of "both"'),
        (
            {"spacecraft": {"inertia_kg_m2": [0.1, 0.1, 0.5]}},
            "spacecraft.inertia_kg_m2: principal moments [0.1, 0.1, 0.5] are not",
        ),
    ],
)
def test_each_kind_of_problem_is_reported_with_its_key(data, expected):
    lines = problems_of(data)
    assert len(lines) == 1, lines
    assert lines[0].startswith(expected), lines[0]


def test_bad_values_in_a_cross_check_are_not_reported_twice():
    # An invalid radius is one problem, not also an orbit-inside-the-body problem.
    assert problems_of({"orbit": {"radius_m": "far"}}) == [
        'orbit.radius_m: expected a number, got a string ("far")'
    ]
    # An invalid long axis skips both checks that read it.
    assert len(problems_of({"world": {"long_axis_m": -1}})) == 1


def test_camera_rate_suggestion_is_a_valid_rate():
    (line,) = problems_of({"simulation": {"dynamics_dt_s": 0.03}})
    suggested = float(line.rsplit("camera_rate_hz = ", 1)[1].rstrip(")"))
    s = scenario_from_dict(
        {"simulation": {"dynamics_dt_s": 0.03, "camera_rate_hz": round(suggested, 12)}}
    )
    assert 1.0 / s.simulation.camera_rate_hz == pytest.approx(0.09, abs=1e-9)


def test_every_problem_is_reported_at_once(tmp_path):
    text = """\
seed = -3
mode = "imag"
[simulation]
dynamics_dt_s = 0.03
[world]
shape = "missing.obj"
subdivisions = 9
[sun]
direction = [0, 0]
[camera]
widht = 640
fov_deg = "wide"
[spacecraft]
max_torque_nm = [0.01, -1, "x"]
"""
    path = write(tmp_path / "bad.toml", text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    header, *lines = message.splitlines()
    assert header == f"invalid scenario {path.resolve()} (10 problems):"
    # Schema order, a section's unknown keys after its own, cross-field checks last.
    assert [line.split(":", 1)[0] for line in lines] == [
        "seed",
        "mode",
        "world.shape",
        "world.subdivisions",
        "sun.direction",
        "camera.fov_deg",
        "camera.widht",
        "spacecraft.max_torque_nm[1]",
        "spacecraft.max_torque_nm[2]",
        "simulation.camera_rate_hz",
    ]
    assert validate_file(path) == lines
    assert f"{(tmp_path / 'missing.obj')}" in message
    assert "did you mean 'camera.width'?" in message


def test_problems_follow_the_schema_order(tmp_path):
    text = "[camera]\nwidth = 1\nheight = 2\n[world]\ncraters = -1\nboulders = 1.5\n"
    lines = validate_file(write(tmp_path / "s.toml", text))
    assert [line.split(":", 1)[0] for line in lines] == [
        "world.craters",
        "world.boulders",
        "camera.width",
        "camera.height",
    ]


def test_validate_file_is_empty_for_a_valid_file(tmp_path):
    assert validate_file(REPO / "scenarios" / "default.toml") == []
    assert validate_file(write(tmp_path / "ok.toml", "[camera]\nwidth = 1024\n")) == []


def test_toml_syntax_error_names_the_file_and_position(tmp_path):
    path = write(tmp_path / "syntax.toml", "seed = 1\nmode = geometric\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f"{path}: TOML syntax error: ")
    assert "line 2, column 8" in message
    assert validate_file(path) == [message]


def test_missing_file_directory_and_non_utf8(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError, match=r"nope\.toml: no such scenario file"):
        load_scenario(missing)
    assert validate_file(missing) == [f"{missing}: no such scenario file"]
    assert validate_file(tmp_path) == [f"{tmp_path}: is a directory, not a scenario file"]
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'name = "caf\xe9"\n')
    assert validate_file(latin)[0].startswith(f"{latin}: not UTF-8 text")


def test_scenario_error_is_a_cffdi_value_error():
    with pytest.raises(ValueError) as info:
        scenario_from_dict({"seed": "x"})
    assert isinstance(info.value, CffdiError)
    with pytest.raises(ScenarioError, match="expected a table of keys"):
        scenario_from_dict([1, 2])  # type: ignore[arg-type]


# --- shape paths -------------------------------------------------------------------------


def test_relative_shape_path_is_resolved_against_the_scenario_folder(tmp_path, monkeypatch):
    model = write(tmp_path / "models" / "apophis.OBJ", "v 0 0 0\n")
    path = write(tmp_path / "cases" / "c1.toml", '[world]\nshape = "../models/apophis.OBJ"\n')
    monkeypatch.chdir(write(tmp_path / "elsewhere" / "x", "").parent)
    s = load_scenario(path)
    assert Path(s.world.shape) == model.resolve()
    assert Path(s.world.shape).is_absolute()
    # Through a relative scenario path too.
    monkeypatch.chdir(tmp_path)
    assert load_scenario(Path("cases") / "c1.toml").world.shape == s.world.shape


def test_shape_paths_from_dicts_absolute_paths_and_missing_files(tmp_path, monkeypatch):
    model = write(tmp_path / "body.stl", "solid x\nendsolid x\n")
    monkeypatch.chdir(tmp_path)
    assert scenario_from_dict({"world": {"shape": "body.stl"}}).world.shape == str(model.resolve())
    other = tmp_path / "sub" / "case.toml"
    lines = problems_of_with_source({"world": {"shape": "body.stl"}}, other)
    assert lines == [
        f"world.shape: shape file not found: {other.parent / 'body.stl'} "
        f'("body.stl" relative to {other.parent})'
    ]
    absolute = scenario_from_dict({"world": {"shape": str(model)}}, source=other)
    assert absolute.world.shape == str(model.resolve())
    (tmp_path / "dir.ply").mkdir()
    (line,) = problems_of({"world": {"shape": "dir.ply"}})
    assert line.startswith("world.shape: shape file is not a file: ")


def problems_of_with_source(data: dict, source: Path) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data, source=source)
    return str(info.value).splitlines()[1:]


# --- round trips and overrides -----------------------------------------------------------


CUSTOM = {
    "name": "case 2",
    "seed": 42,
    "mode": "image",
    "simulation": {"duration_s": 30.0, "dynamics_dt_s": 0.01, "camera_rate_hz": 5.0},
    "world": {"landmarks": 1000, "craters": 0, "long_axis_m": 500.0},
    "sun": {"direction": [1.0, 2.0, -2.0]},
    "orbit": {"radius_m": 1500.0, "phase_deg": 90, "retrograde": True},
    "camera": {"width": 1024, "height": 768, "fov_deg": 20.0},
    "spacecraft": {"initial_rate_rad_s": [0.0, 0.0, 0.05], "inertia_kg_m2": [1.0, 2.0, 2.5]},
    "noise": {"process_position_m": 1e-4},
}


def test_to_dict_round_trip(tmp_path):
    write(tmp_path / "m.ply", "ply\n")
    s = scenario_from_dict(
        {**CUSTOM, "world": {**CUSTOM["world"], "shape": "m.ply"}}, source=tmp_path / "s.toml"
    )
    d = s.to_dict()
    assert d["sun"]["direction"] == pytest.approx([1 / 3, 2 / 3, -2 / 3], abs=1e-15)
    assert isinstance(d["spacecraft"]["inertia_kg_m2"], list)
    assert "source" not in d
    again = scenario_from_dict(d)
    assert again == s
    assert again.sun.direction == s.sun.direction  # exactly: a unit vector is kept as given
    assert Scenario().to_dict() == scenario_from_dict(Scenario().to_dict()).to_dict()


def test_to_toml_round_trip(tmp_path):
    s = scenario_from_dict(CUSTOM)
    for comments in (True, False):
        path = write(tmp_path / f"s{comments}.toml", to_toml(s, comments=comments))
        assert load_scenario(path) == s


def test_with_overrides_validates_and_keeps_the_rest():
    s = scenario_from_dict(CUSTOM)
    t = with_overrides(s, {"camera.fov_deg": 45, "seed": 7, "orbit.retrograde": False})
    assert (t.camera.fov_deg, t.seed, t.orbit.retrograde) == (45.0, 7, False)
    assert dataclasses.replace(t, camera=s.camera, seed=s.seed, orbit=s.orbit) == s
    assert s.with_overrides({"noise.process_rate_rad_s": 0.0}).noise.process_rate_rad_s == 0.0
    u = with_overrides(s, {"camera": {"width": 640}})
    assert (u.camera.width, u.camera.height, u.camera.fov_deg) == (640, 768, 20.0)
    with pytest.raises(ScenarioError) as info:
        with_overrides(s, {"camera.fov": 45, "orbit.radius_m": 1.0})
    assert "camera.fov: unknown key; did you mean 'camera.fov_deg'?" in str(info.value)
    assert "orbit.radius_m: 1 m is inside the body" in str(info.value)


# --- the schema itself and the module entry point ----------------------------------------


def test_every_key_is_documented():
    for name, cls, doc in iter_sections(Scenario):
        assert doc and cls.__doc__, name
        for key, spec in iter_specs(cls):
            assert spec.doc.endswith("."), f"{name}.{key}"
    assert sorted(set(all_dotted_keys())) == sorted(all_dotted_keys())


def test_a_schema_mistake_fails_at_definition():
    with pytest.raises(TypeError, match="does not match kind int"):

        @config_section
        class Bad:
            x: float = setting(1, "An integer default for a float key.")

    @config_section
    class Good:
        x: float = setting(1.0, "A float key.", gt=0.0)

    assert Good().x == 1.0


def test_module_entry_point_writes_and_checks(tmp_path, capsys):
    target = tmp_path / "scenario.md"
    assert scenario_main(["--write", str(target)]) == 0
    assert target.read_text(encoding="utf-8") == schema_markdown()
    assert scenario_main(["--check", str(target)]) == 0
    target.write_text("stale", encoding="utf-8")
    assert scenario_main(["--check", str(target)]) == 1
    assert "out of date" in capsys.readouterr().err
    assert scenario_main(["--toml", "--check", str(REPO / "scenarios" / "default.toml")]) == 0
    assert scenario_main(["--check", str(REPO / "docs" / "scenario.md")]) == 0
