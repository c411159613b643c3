"""Cost of a plan of the MCTS planner (planner.h) on one core, at a state of a real flight: the
mild dynamic-scene case 0.3 s after the fault's onset, flown without FDI, the scenario's
Diagnoser (30 draws per hypothesis over δ0..δ3, the mesh's visibility).

- The pieces of an edge: Diagnoser.score_control (sample_all and the EI against the ED of the
  scored belief) and one frame of the EKF's prediction (predict_belief).
- A plan at the default budget (PlannerConfig()). Target: 100 ms, the FDI step's period.
- A depth-3 plan of 256 simulations, widening α = 0.5, at the default hold. Target: 100 ms.
- The same depth-3 search in plain Python (the MCTS below, calling the bound EI scoring and
  belief prediction with planner.cpp's streams for the depths, so that an edge's
  reward is the C++ one bit for bit; only the widening order is numpy's), timed in the same
  run, and the ratio; the largest difference of the root edges' rewards between the two.

The default budget in planner.h was chosen from these figures: an edge costs a few ms, almost
all of it the sampler's (about 7 ms then, 2.7 ms now), so a plan within 100 ms scores one level
over the nine perturbations. Medians over rounds; asserts nothing.

    taskset -c 0 python benchmarks/bench_planner.py [--rounds R] [--scenario FILE]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cffdi._core import Diagnoser, MctsPlanner, Plan, PlannerConfig, Rng, state_difference
from cffdi.diagnosis import make_diagnoser
from cffdi.ei_controls import belief_at
from cffdi.episode import FdiStepInput
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

REPO = Path(__file__).resolve().parents[1]
MASK = (1 << 64) - 1
WIDENING_STREAM = 0xFFFFFFFF
Array = NDArray[np.float64]


def _mix(z: int) -> int:
    """splitmix64's finaliser, as planner.cpp seeds the depths' generators."""
    z = (z + 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def stream_seed(seed: int, plan: int, stream: int) -> int:
    return _mix(_mix(_mix(seed) ^ plan) ^ stream)


@dataclass
class Node:
    parent: int
    row: int
    depth: int
    x: Array
    p: Array
    visits: int = 0
    q: float = 0.0
    reward: float = 0.0
    evaluated: bool = False
    expanded: bool = False
    children: list[int] = field(default_factory=list)
    order: list[int] = field(default_factory=list)
    # The prior control's edges from this node's belief that a rollout scored (reward, belief
    # after): the node's prior-control child and that child's rollout take them.
    prior: list[tuple[float, Array, Array]] = field(default_factory=list)


class PythonMcts:
    """Algorithm 1 as planner.cpp runs it, in Python over the bound pieces."""

    def __init__(self, config: PlannerConfig, sim: Simulation, diagnoser: Diagnoser) -> None:
        self.c = config
        self.sim = sim
        self.diagnoser = diagnoser
        self.u = np.asarray(config.perturbations)
        zero = np.flatnonzero(np.all(self.u == 0.0, axis=1))
        self.prior_row = int(zero[0]) if zero.size else -1
        self.plans = 0
        self.edges = 0

    def applied(self, x: Array, row: int) -> Array:
        u = self.sim.controller.torque(x)
        return self.sim.dynamics.saturate(u + self.u[row] if row >= 0 else u)

    def edge(self, x: Array, p: Array, row: int, depth: int) -> tuple[float, Array, Array]:
        self.edges += 1
        for _ in range(self.c.hold_frames - 1):
            x, p = self.diagnoser.sampler.predict_belief(x, p, self.applied(x, row)[None, :])
        torque = self.applied(x, row)
        rng = Rng(stream_seed(self.c.seed, self.plans, depth))
        ei = self.diagnoser.score_control(
            x, p, torque, self.sun, rng, self.rejections, weights=self.weights
        ).ei
        x, p = self.diagnoser.sampler.predict_belief(x, p, torque[None, :])
        deviation = float(np.linalg.norm(state_difference(x, self.sim.controller.reference(x))))
        penalty = max(0.0, deviation - self.c.tracking_tolerance)
        return ei - self.c.tracking_weight * penalty, x, p

    def rollout(self, node: Node) -> float:
        for d in range(node.depth + len(node.prior), self.c.depth):
            x, p = (node.prior[-1][1], node.prior[-1][2]) if node.prior else (node.x, node.p)
            node.prior.append(self.edge(x, p, self.prior_row, d))
        total, scale = 0.0, 1.0
        for r, _, _ in node.prior:
            total += scale * r
            scale *= self.c.discount
        return total

    def select(self, h: Node) -> int:
        for c in h.children:
            if self.nodes[c].visits == 0:
                return c
        log_n = math.log(sum(self.nodes[c].visits for c in h.children))
        span = self.q_max - self.q_min

        def score(c: int) -> float:
            n = self.nodes[c]
            q = (n.q - self.q_min) / span if span > 0 else 0.0
            return q + self.c.exploration * math.sqrt(log_n / n.visits)

        return max(h.children, key=score)

    def simulate(self, index: int) -> float:
        h = self.nodes[index]
        if h.depth == self.c.depth:
            return 0.0
        if not h.expanded:
            h.expanded = True
            return self.rollout(h)
        descents = h.visits + 1 if index == 0 else h.visits
        limit = min(len(self.u), math.ceil(descents**self.c.widening - 1e-9))
        if len(h.children) < limit:
            row = h.order[len(h.children)]
            self.nodes.append(Node(index, row, h.depth + 1, h.x, h.p))
            self.nodes[-1].order = list(self.order_rng.permutation(len(self.u)))
            h.children.append(len(self.nodes) - 1)
        c = self.select(h)
        child = self.nodes[c]
        if not child.evaluated:
            if child.row == self.prior_row and h.prior:
                (child.reward, child.x, child.p), *child.prior = h.prior
            else:
                child.reward, child.x, child.p = self.edge(h.x, h.p, child.row, h.depth)
            child.evaluated = True
        ret = child.reward + self.c.discount * self.simulate(c)
        child.visits += 1
        child.q += (ret - child.q) / child.visits
        self.q_min, self.q_max = min(self.q_min, child.q), max(self.q_max, child.q)
        return ret

    def plan(self, step: FdiStepInput) -> int:
        self.sun = self.sim.sun_direction
        self.rejections = step.consecutive_rejections
        self.weights = np.asarray(self.diagnoser.passive.weights)
        self.order_rng = np.random.default_rng(
            stream_seed(self.c.seed, self.plans, WIDENING_STREAM)
        )
        root = Node(-1, -1, 0, step.belief, step.covariance, evaluated=True, expanded=True)
        root.order = list(self.order_rng.permutation(len(self.u)))
        self.nodes = [root]
        self.edges = 0
        self.q_min, self.q_max = math.inf, -math.inf
        for _ in range(self.c.simulations):
            self.simulate(0)
            root.visits += 1
        self.plans += 1
        best = max(root.children, key=lambda c: self.nodes[c].q)
        return self.nodes[best].row


def median_ms(fn: object, rounds: int) -> float:
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--scenario", type=Path, default=REPO / "scenarios" / "case1_dynamic_scene_mild.toml"
    )
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    sim = build_simulation(scenario)
    onset = scenario.fault.onset_s if scenario.fault.kind != "none" else 1.5
    step = belief_at(sim, onset + 0.3)
    diagnoser = make_diagnoser(sim)
    sun = sim.sun_direction
    x, p = step.belief, step.covariance
    defaults = PlannerConfig()
    print(
        f"scenario {args.scenario.name} at t = {step.t:.2f} s: {sim.landmark_map.size} landmarks,"
        f" {len(diagnoser.hypotheses)} hypotheses x {diagnoser.sampler.config.samples} draws,"
        f" {len(defaults.perturbations)} perturbations (medians of {args.rounds} rounds)"
    )

    applied = np.array(
        [sim.dynamics.saturate(sim.controller.torque(x) + u) for u in defaults.perturbations]
    )
    rng = Rng(1)
    score = median_ms(
        lambda: diagnoser.score_control(x, p, applied[1], sun, rng, step.consecutive_rejections),
        3 * args.rounds,
    )
    predict = median_ms(
        lambda: diagnoser.sampler.predict_belief(x, p, applied[:1]), 10 * args.rounds
    )
    print(f"score_control (one edge's EI)            {score:8.2f} ms")
    print(f"predict_belief, one frame                {predict:8.2f} ms")

    def run(config: PlannerConfig) -> tuple[float, MctsPlanner, Plan]:
        planner = MctsPlanner(config, sim.controller)
        plans: list[Plan] = []

        def plan() -> None:
            plans.append(planner.plan(diagnoser, x, p, sun, step.consecutive_rejections))

        ms = median_ms(plan, args.rounds)
        return ms, planner, plans[-1]

    ms, planner, _ = run(defaults)
    tree = planner.tree()
    print(
        f"default plan (depth {defaults.depth}, {defaults.simulations} simulations, hold "
        f"{defaults.hold_frames}): {ms:8.2f} ms, {len(tree)} nodes   target 100 ms"
    )
    # α = 0.5 here: with the default α = 1 (made for one level over nine perturbations) nearly
    # every simulation of a three-level tree would open a node and its rollout.
    deep = PlannerConfig(depth=3, simulations=256, widening=0.5)
    ms_cpp, planner, last = run(deep)
    tree = planner.tree()
    # Without the shared rollouts every evaluated node and every rollout edge would be scored.
    unshared = sum(n.evaluated for n in tree[1:]) + sum(
        deep.depth - n.depth for n in tree[1:] if n.expanded
    )
    print(
        f"depth 3, 256 simulations, alpha 0.5, hold {deep.hold_frames}, C++:    {ms_cpp:8.2f} ms, "
        f"{len(tree)} nodes, {last.edges} edges scored ({unshared} without the shared rollouts)"
        "   target 100 ms"
    )
    mcts = PythonMcts(deep, sim, diagnoser)
    ms_py = median_ms(lambda: mcts.plan(step), args.rounds)
    print(
        f"depth 3, 256 simulations, alpha 0.5, hold {deep.hold_frames}, Python: {ms_py:8.2f} ms, "
        f"{len(mcts.nodes)} nodes, {mcts.edges} edges scored   Python / C++ = {ms_py / ms_cpp:.2f}"
    )
    cpp = {tree[c].perturbation: tree[c].reward for c in tree[0].children}
    python = {mcts.nodes[c].row: mcts.nodes[c].reward for c in mcts.nodes[0].children}
    differences = [abs(cpp[k] - python[k]) for k in cpp.keys() & python.keys()]
    print(f"root edges' rewards, C++ - Python: at most {max(differences):.3g} nats")


if __name__ == "__main__":
    main()
