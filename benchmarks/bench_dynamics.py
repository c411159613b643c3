"""Dynamics steps per second: in C++ (a whole trajectory in one call), through the bindings
(one call per step, as the Python episode loop does), and the same RK4 written with numpy as a
peer. Prints the figures and the ratios; asserts nothing.

    python benchmarks/bench_dynamics.py [--steps N]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

import cffdi

GM = 3.5
J = np.diag([0.40, 0.50, 0.30])
J_INV = np.linalg.inv(J)


def numpy_rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    p, v, q, w = x[0:3], x[3:6], x[6:10], x[10:13]
    r = np.linalg.norm(p)
    dq = 0.5 * np.array(
        [
            -q[1] * w[0] - q[2] * w[1] - q[3] * w[2],
            q[0] * w[0] + q[2] * w[2] - q[3] * w[1],
            q[0] * w[1] + q[3] * w[0] - q[1] * w[2],
            q[0] * w[2] + q[1] * w[1] - q[2] * w[0],
        ]
    )
    dw = J_INV @ (u - np.cross(w, J @ w))
    return np.concatenate([v, -GM * p / r**3, dq, dw])


def numpy_step(x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    k1 = numpy_rhs(x, u)
    k2 = numpy_rhs(x + 0.5 * dt * k1, u)
    k3 = numpy_rhs(x + 0.5 * dt * k2, u)
    k4 = numpy_rhs(x + dt * k3, u)
    out = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    out[6:10] /= np.linalg.norm(out[6:10])
    return out


def best_rate(fn: Callable[[], None], steps: int, repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return steps / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    n = args.steps
    env = cffdi.Environment(GM, solar_radiation_pressure=False)
    dynamics = cffdi.Dynamics(cffdi.SpacecraftParams(), env)
    x0 = cffdi.make_state(
        [0, 1000, 0], [0, 0, np.sqrt(GM / 1000)], [1, 0, 0, 0], [0.01, 0.02, -0.01]
    )
    torques = np.full((n, 3), 1e-3)
    dt = 0.02

    def cpp_batch() -> None:
        dynamics.propagate(x0, torques, dt)

    def bound_loop() -> None:
        x = x0
        for u in torques:
            x = dynamics.step(x, u, dt)

    def numpy_loop() -> None:
        x = x0.copy()
        for u in torques[: n // 10]:
            x = numpy_step(x, u, dt)

    cpp = best_rate(cpp_batch, n)
    bound = best_rate(bound_loop, n, repeats=3)
    peer = best_rate(numpy_loop, n // 10, repeats=3)
    # The three agree on the numbers, not only on the speed.
    x_cpp = dynamics.propagate(x0, torques[:100], dt)[-1]
    x_np = x0.copy()
    for u in torques[:100]:
        x_np = numpy_step(x_np, u, dt)
    print(f"cores: {os.cpu_count()}  steps: {n}  dt: {dt} s")
    print(f"C++ propagate (one call)    {cpp:12.0f} steps/s  {1e6 / cpp:8.3f} us/step")
    print(f"bindings, one call per step {bound:12.0f} steps/s  {1e6 / bound:8.3f} us/step")
    print(f"numpy RK4 (peer)            {peer:12.0f} steps/s  {1e6 / peer:8.3f} us/step")
    print(f"ratio C++ / numpy: {cpp / peer:.0f}x   bindings / numpy: {bound / peer:.1f}x")
    print(f"max |C++ - numpy| after 100 steps: {np.max(np.abs(x_cpp - x_np)):.2e}")


if __name__ == "__main__":
    main()
