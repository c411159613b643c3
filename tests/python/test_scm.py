"""The structural causal model: its graph, the do-operator and the counterfactual query."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cffdi import CffdiError, Diagnoser, FaultKind, Rng
from cffdi.sampler import FAULT_KINDS, diagnosis_sampler
from cffdi.scm import FAULT_MODES, CausalModel, ancestors, fault_hypotheses


def test_graph_is_the_papers() -> None:
    m = CausalModel()
    assert m.parents("r") == ["delta", "eps_r", "x", "x_prev"]
    assert "e" not in m.parents("r")  # the environment acts on r only through delta
    assert m.parents("delta") == ["e", "x"]
    assert m.parents("x") == ["u", "x_prev"]
    assert "e" in ancestors(m, "r")


def test_do_cuts_incoming_edges_and_records_the_values() -> None:
    m = CausalModel()
    d = m.do(u=np.zeros(3), delta="sensor_damage")
    assert d.parents("delta") == [] and d.parents("u") == []
    assert ("e", "delta") in d.removed and ("x_prev", "u") in d.removed
    assert "e" not in ancestors(d, "r")  # after do(delta), e no longer reaches r
    assert d.interventions["delta"] == "sensor_damage"
    assert m.parents("delta") == ["e", "x"]  # the original model is untouched
    assert d.do(delta="none").interventions["delta"] == "none"
    assert "removed by do()" in str(d) and "do('sensor_damage')" in str(d)
    assert "color=orange" in d.to_dot()


def test_bad_interventions_and_queries_are_named() -> None:
    m = CausalModel()
    with pytest.raises(CffdiError, match="exogenous"):
        m.do(e=1.0)
    with pytest.raises(CffdiError, match="no node"):
        m.do(nonsense=1.0)
    with pytest.raises(CffdiError, match="at least one"):
        m.do()
    with pytest.raises(CffdiError, match=r"\['u'\]"):
        m.do(delta="none").query(lambda _: np.zeros((3, 6)), lambda s: s)


def test_query_samples_and_fits() -> None:
    rng = np.random.default_rng(0)
    seen = {}

    def sample(interventions):
        seen.update(interventions)
        return rng.normal(size=(30, 6))

    class Fitted:
        def __init__(self, samples):
            self.mean = samples.mean(axis=0)

        def log_density(self, r):
            return -0.5 * np.sum((r - self.mean) ** 2, axis=1)

    q = CausalModel().do(u=[0.0, 0.0, 0.0], delta="dynamic_scene").query(sample, Fitted)
    assert q.samples.shape == (30, 6)
    assert seen["delta"] == "dynamic_scene"
    assert q.log_density(q.density.mean).shape == (1,)
    with pytest.raises(CffdiError, match="N x D"):
        CausalModel().do(u=0, delta="none").query(lambda _: np.zeros(6), Fitted)


def test_draw_writes_a_picture(tmp_path: Path) -> None:
    path = CausalModel().do(u=[0, 0, 0], delta="none").draw(tmp_path / "scm.png")
    assert path.stat().st_size > 1000


def test_the_hypotheses_are_the_do_of_each_fault_mode() -> None:
    m = CausalModel()
    hypotheses = m.hypotheses()
    assert [h.interventions["delta"] for h in hypotheses] == list(FAULT_MODES)
    assert all(h.parents("delta") == [] for h in hypotheses)
    assert fault_hypotheses() == list(FAULT_MODES) == list(FAULT_KINDS)
    assert fault_hypotheses(m)[0] == FaultKind.none


def test_a_hypothesis_set_is_refused_without_delta_0_or_with_a_repeat() -> None:
    with pytest.raises(CffdiError, match=r"start with FaultKind\.none"):
        CausalModel(fault_modes=(FaultKind.sensor_damage, FaultKind.none))
    with pytest.raises(CffdiError, match=r"start with FaultKind\.none"):
        CausalModel(fault_modes=(FaultKind.none,))
    with pytest.raises(CffdiError, match="repeat"):
        CausalModel(fault_modes=(FaultKind.none, FaultKind.sensor_damage, FaultKind.sensor_damage))
    with pytest.raises(CffdiError, match="FaultKind values"):
        CausalModel(fault_modes=(FaultKind.none, "sensor_damage"))  # type: ignore[arg-type]


def test_the_diagnoser_takes_the_models_hypotheses(default_simulation) -> None:
    model = CausalModel(fault_modes=(FaultKind.none, FaultKind.visually_deprived))
    d = Diagnoser(diagnosis_sampler(default_simulation), fault_hypotheses(model))
    assert d.hypotheses == [FaultKind.none, FaultKind.visually_deprived]
    x = default_simulation.initial_state
    step = d.step(x, np.zeros((12, 12)), np.zeros(3), np.full(6, 0.1), np.ones(3), Rng(0))
    assert step.weights.shape == (1,)
