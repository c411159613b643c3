"""Shared fixtures: the default scenario is built once per test session (a few seconds)."""

from __future__ import annotations

from pathlib import Path

import pytest

from cffdi.scenario import Scenario, load_scenario
from cffdi.simulation import Simulation, build_simulation

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def default_scenario() -> Scenario:
    return load_scenario(REPO / "scenarios" / "default.toml")


@pytest.fixture(scope="session")
def default_simulation(default_scenario: Scenario) -> Simulation:
    return build_simulation(default_scenario)
