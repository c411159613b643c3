"""The structural causal model of the paper's Fig. 5, as an explicit graph, with Pearl's
do-operator and the counterfactual query p_cf(r | x_past, do(u), do(δ_j)) of its eq.
(intervention).

Endogenous variables: the control u, the states of the window x_{k-1} (observed: the EKF's
belief, the abduction) and x_k, the fault mode δ and the reliability tests r. Exogenous:
ε_u (what drives the control besides the state), ε_r (the tests' own noise) and e (the
environment: lighting, the scene). Edges: ε_u → u, x_{k-1} → u (the controller closes the
loop), x_{k-1} → x_k, u → x_k, e → δ, x_k → δ (a fault can depend on where the robot is),
δ → r, x_{k-1} → r, x_k → r (the window), ε_r → r. There is no e → r edge: the environment
acts on the tests only through the fault mode.

``do(u=..., delta=...)`` removes the incoming edges of the intervened nodes and records the
values; :meth:`CausalModel.query` then evaluates the counterfactual by the C++ sampler: abduction
is the belief at k-1, action sets u and δ_j, prediction samples x_k and the randomised fault
scenario and evaluates r on the geometric perception model.

The hypothesis set H of the diagnosis is the model's do(δ = δ_j), one per fault mode the δ node
can take (:attr:`CausalModel.fault_modes`, δ_0 first): :meth:`CausalModel.hypotheses` gives the
intervened models and :func:`fault_hypotheses` their fault modes, the list the C++ Diagnoser
takes. A fault mode is a FaultKind, because the sampler must know how to draw it (faults.h).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cffdi._core import FaultKind
from cffdi.errors import CffdiError


@dataclass(frozen=True)
class Node:
    """A variable of the model."""

    name: str
    exogenous: bool
    doc: str


NODES = (
    Node("eps_u", True, "exogenous drive of the control"),
    Node("eps_r", True, "noise of the reliability tests"),
    Node("e", True, "environment: lighting, scene, sensor condition"),
    Node("x_prev", False, "state x_{k-1} (observed through the EKF belief)"),
    Node("u", False, "control input over the frame"),
    Node("x", False, "state x_k"),
    Node("delta", False, "fault mode"),
    Node("r", False, "reliability tests r_1..r_D"),
)
EDGES = (
    ("eps_u", "u"),
    ("x_prev", "u"),
    ("x_prev", "x"),
    ("u", "x"),
    ("e", "delta"),
    ("x", "delta"),
    ("delta", "r"),
    ("x_prev", "r"),
    ("x", "r"),
    ("eps_r", "r"),
)

# The values of the δ node: δ_0 (no fault) first, then the paper's δ_1..δ_3.
FAULT_MODES = (
    FaultKind.none,
    FaultKind.dynamic_scene,
    FaultKind.sensor_damage,
    FaultKind.visually_deprived,
)


@dataclass(frozen=True)
class Query:
    """Samples of r (N x D) under one intervention and the density fitted to them."""

    interventions: Mapping[str, Any]
    samples: NDArray[np.float64]
    density: Any

    def log_density(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """log p_cf(r | x_past, do(...)) at one (D,) or several (M, D) test vectors."""
        return np.asarray(self.density.log_density(np.atleast_2d(r)))


@dataclass(frozen=True)
class CausalModel:
    """The SCM: its nodes, its edges and the interventions applied so far."""

    nodes: tuple[Node, ...] = NODES
    edges: frozenset[tuple[str, str]] = field(default_factory=lambda: frozenset(EDGES))
    interventions: Mapping[str, Any] = field(default_factory=dict)
    removed: frozenset[tuple[str, str]] = frozenset()
    fault_modes: tuple[FaultKind, ...] = FAULT_MODES

    def __post_init__(self) -> None:
        names = {n.name for n in self.nodes}
        for parent, child in self.edges | self.removed:
            if parent not in names or child not in names:
                raise CffdiError(f"edge {parent} -> {child} names an unknown node")
        modes = self.fault_modes
        if any(not isinstance(m, FaultKind) for m in modes):
            raise CffdiError(f"fault_modes must be FaultKind values, got {modes}")
        if len(modes) < 2 or modes[0] != FaultKind.none:
            raise CffdiError(
                f"fault_modes must start with FaultKind.none (δ_0) and hold a fault, got {modes}"
            )
        if len(set(modes)) != len(modes):
            raise CffdiError(f"fault_modes must not repeat a mode, got {modes}")

    @property
    def names(self) -> list[str]:
        """Node names, in declaration order."""
        return [n.name for n in self.nodes]

    def node(self, name: str) -> Node:
        """The node called `name`."""
        for n in self.nodes:
            if n.name == name:
                return n
        raise CffdiError(f"no node {name!r}; nodes are {self.names}")

    def parents(self, name: str) -> list[str]:
        """Direct causes of `name` in the (possibly intervened) model."""
        self.node(name)
        return sorted(p for p, c in self.edges if c == name)

    def children(self, name: str) -> list[str]:
        """Direct effects of `name`."""
        self.node(name)
        return sorted(c for p, c in self.edges if p == name)

    def do(self, **assignments: Any) -> CausalModel:
        """Pearl's do(X = x): a new model whose intervened nodes have no incoming edges.

        Only endogenous nodes can be intervened on; intervening twice overrides the value.
        """
        if not assignments:
            raise CffdiError("do() needs at least one assignment, e.g. do(delta=...)")
        for name in assignments:
            if self.node(name).exogenous:
                raise CffdiError(f"{name} is exogenous: intervene on an endogenous node")
        cut = frozenset((p, c) for p, c in self.edges if c in assignments)
        return replace(
            self,
            edges=self.edges - cut,
            interventions={**self.interventions, **assignments},
            removed=self.removed | cut,
        )

    def hypotheses(self) -> list[CausalModel]:
        """The hypothesis set H: the model under do(delta = δ_j) for each fault mode, δ_0 first."""
        return [self.do(delta=mode) for mode in self.fault_modes]

    def query(
        self,
        sample: Callable[[Mapping[str, Any]], NDArray[np.float64]],
        fit: Callable[[NDArray[np.float64]], Any],
    ) -> Query:
        """p_cf(r | x_past, do(u), do(δ)) by sampling: needs do() on both u and delta.

        `sample(interventions)` returns the N x D counterfactual draws of r (the C++
        CounterfactualSampler in practice); `fit(samples)` the density model.
        """
        missing = {"u", "delta"} - set(self.interventions)
        if missing:
            raise CffdiError(f"the counterfactual query needs do() on {sorted(missing)}")
        samples = np.asarray(sample(self.interventions), dtype=np.float64)
        if samples.ndim != 2 or samples.shape[0] < 2:
            raise CffdiError(
                f"the sampler must return N x D draws with N >= 2, got {samples.shape}"
            )
        return Query(dict(self.interventions), samples, fit(samples))

    def __str__(self) -> str:
        lines = ["CausalModel"]
        for n in self.nodes:
            kind = "exogenous" if n.exogenous else "endogenous"
            value = (
                f" := do({self.interventions[n.name]!r})" if n.name in self.interventions else ""
            )
            parents = ", ".join(self.parents(n.name)) or "-"
            lines.append(f"  {n.name:7s} {kind:10s} parents: {parents}{value}   ({n.doc})")
        if self.removed:
            cut = ", ".join(f"{p} -> {c}" for p, c in sorted(self.removed))
            lines.append(f"  removed by do(): {cut}")
        return "\n".join(lines)

    def to_dot(self) -> str:
        """Graphviz text: exogenous nodes dashed, removed edges orange as in the paper."""
        out = ["digraph scm {", "  rankdir=LR;"]
        for n in self.nodes:
            style = "dashed" if n.exogenous else "solid"
            out.append(f'  {n.name} [style={style}, tooltip="{n.doc}"];')
        for p, c in sorted(self.edges):
            out.append(f"  {p} -> {c}{' [style=dotted]' if self.node(p).exogenous else ''};")
        for p, c in sorted(self.removed):
            out.append(f"  {p} -> {c} [color=orange, style=dashed];")
        out.append("}")
        return "\n".join(out)

    def draw(self, path: Path) -> Path:
        """Draw the graph with matplotlib (removed edges in orange, exogenous inputs dotted)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4), dpi=120)
        for p, c in sorted(self.edges | self.removed):
            (x0, y0), (x1, y1) = LAYOUT[p], LAYOUT[c]
            removed = (p, c) in self.removed
            ax.annotate(
                "",
                xy=(x1, y1),
                xytext=(x0, y0),
                arrowprops={
                    "arrowstyle": "->",
                    "color": "tab:orange" if removed else "k",
                    "linestyle": ":" if self.node(p).exogenous or removed else "-",
                    "shrinkA": 14,
                    "shrinkB": 14,
                },
            )
        for n in self.nodes:
            x, y = LAYOUT[n.name]
            label = n.name + (
                f"\n= {self.interventions[n.name]}" if n.name in self.interventions else ""
            )
            ax.text(
                x,
                y,
                label,
                ha="center",
                va="center",
                fontsize=9,
                bbox={"boxstyle": "round", "fc": "white", "ls": "--" if n.exogenous else "-"},
            )
        ax.set_xlim(-0.5, 4.5)
        ax.set_ylim(-0.5, 2.5)
        ax.axis("off")
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
        return path


LAYOUT = {
    "eps_u": (0.0, 2.0),
    "x_prev": (0.0, 0.0),
    "u": (1.3, 2.0),
    "x": (2.0, 0.9),
    "e": (2.6, 2.3),
    "delta": (3.2, 1.5),
    "eps_r": (4.2, 2.3),
    "r": (4.0, 0.2),
}


def fault_hypotheses(model: CausalModel | None = None) -> list[FaultKind]:
    """The fault mode of each hypothesis' do(δ_j), δ_0 first: the C++ Diagnoser's hypotheses.

    `model` defaults to the paper's, whose fault modes are :data:`FAULT_MODES`.
    """
    model = CausalModel() if model is None else model
    return [h.interventions["delta"] for h in model.hypotheses()]


def ancestors(model: CausalModel, name: str) -> set[str]:
    """Every node with a directed path into `name`."""
    seen: set[str] = set()
    frontier: Iterable[str] = model.parents(name)
    while frontier:
        nxt: list[str] = []
        for p in frontier:
            if p not in seen:
                seen.add(p)
                nxt.extend(model.parents(p))
        frontier = nxt
    return seen
