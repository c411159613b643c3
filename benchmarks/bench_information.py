"""Cost of the information metrics at one control: EI(u | delta_i) for 3 faults (4 hypotheses
with delta_0) from 30 counterfactual draws of the 6 reliability tests each, against an ED of
the fault-free Gaussians at K admissible controls (Remark 1) with 200 Monte Carlo draws per
detection KL. Gaussian models: the isolation KLs are closed-form.

Timed twice in one run: the C++ core (one bound call, effective_information, arguments
converted at the boundary and the GIL released) and the same computation written with
numpy/scipy. Prints medians over rounds and their ratio; asserts nothing.

    python benchmarks/bench_information.py [--repeats N] [--rounds R] [--controls K]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from scipy import stats
from scipy.special import logsumexp

import cffdi._core as core

TESTS = 6
DRAWS = 30
HYPOTHESES = 4
KL_DRAWS = 200


def kl_closed_form(m0: np.ndarray, s0: np.ndarray, m1: np.ndarray, s1: np.ndarray) -> float:
    c1 = np.linalg.cholesky(s1)
    a = np.linalg.solve(c1, np.linalg.cholesky(s0))
    b = np.linalg.solve(c1, m1 - m0)
    log_det = 2.0 * (np.log(np.diag(c1)).sum() - np.log(np.diag(np.linalg.cholesky(s0))).sum())
    return 0.5 * (np.sum(a * a) + b @ b - m0.size + log_det)


def numpy_ei(
    hypotheses: list[np.ndarray], healthy: list[np.ndarray], rng: np.random.Generator
) -> np.ndarray:
    """EI per fault, the way one would write it with numpy and scipy."""
    reg = core.DEFAULT_REGULARIZATION * np.eye(TESTS)
    fits = [(x.mean(axis=0), np.cov(x, rowvar=False) + reg) for x in hypotheses]
    ed = [stats.multivariate_normal(x.mean(axis=0), np.cov(x, rowvar=False) + reg) for x in healthy]
    log_w = -np.log(len(ed))
    m = len(fits) - 1
    ei = np.zeros(m)
    for i in range(1, m + 1):
        mean, cov = fits[i]
        p = stats.multivariate_normal(mean, cov)
        draws = p.rvs(size=KL_DRAWS, random_state=rng)
        log_q = logsumexp(np.stack([c.logpdf(draws) for c in ed]) + log_w, axis=0)
        ei[i - 1] = np.mean(p.logpdf(draws) - log_q)
        ei[i - 1] += sum(kl_closed_form(mean, cov, *fits[j]) for j in range(1, m + 1) if j != i)
    return ei


def per_call_us(fn: Callable[[], object], repeats: int, rounds: int) -> float:
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(repeats):
            fn()
        times.append((time.perf_counter() - start) / repeats * 1e6)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=2000, help="calls per round (C++)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--controls", type=int, default=5, help="admissible controls in the ED")
    args = parser.parse_args()

    gen = np.random.default_rng(0)
    hypotheses = [
        np.tanh(np.abs(gen.normal(0.3 * k, 0.5, size=(DRAWS, TESTS)))) for k in range(HYPOTHESES)
    ]
    healthy = [
        np.tanh(np.abs(gen.normal(0.1 * k, 0.5, size=(DRAWS, TESTS)))) for k in range(args.controls)
    ]
    config = core.InformationConfig(kl_draws=KL_DRAWS)
    ed = core.effect_distribution(healthy, config)
    rng = core.Rng(1)

    cpp_us = per_call_us(
        lambda: core.effective_information(hypotheses, ed, config, rng), args.repeats, args.rounds
    )
    cpp_with_ed_us = per_call_us(
        lambda: core.effective_information(
            hypotheses, core.effect_distribution(healthy, config), config, rng
        ),
        args.repeats,
        args.rounds,
    )
    np_us = per_call_us(
        lambda: numpy_ei(hypotheses, healthy, gen), max(1, args.repeats // 20), args.rounds
    )
    kde_config = core.InformationConfig(model=core.DensityModel.Kde)
    kde_ed = core.effect_distribution(healthy, kde_config)
    kde_us = per_call_us(
        lambda: core.effective_information(hypotheses, kde_ed, kde_config, rng),
        max(1, args.repeats // 10),
        args.rounds,
    )

    cpp_ei = core.effective_information(hypotheses, ed, config, core.Rng(1))
    ref_ei = numpy_ei(hypotheses, healthy, np.random.default_rng(1))
    print(
        f"EI, {HYPOTHESES} hypotheses x {DRAWS} draws x {TESTS} tests, ED of "
        f"{args.controls} controls, {KL_DRAWS} KL draws (medians of {args.rounds} rounds)"
    )
    print(f"  C++ effective_information (Gaussian)        {cpp_us:9.1f} us")
    print(f"  C++ incl. fitting the ED each call          {cpp_with_ed_us:9.1f} us")
    print(f"  numpy/scipy, same computation (fits the ED) {np_us:9.1f} us")
    print(f"  ratio numpy/scipy : C++ (both fitting ED)   {np_us / cpp_with_ed_us:9.1f} x")
    print(f"  C++ effective_information (KDE, pooled ED)  {kde_us:9.1f} us")
    print(f"  EI C++    {np.array2string(cpp_ei, precision=3)}")
    print(f"  EI numpy  {np.array2string(ref_ei, precision=3)} (Monte Carlo: other draws)")


if __name__ == "__main__":
    main()
