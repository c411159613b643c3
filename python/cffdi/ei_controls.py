"""The Effective Information of each admissible control under each fault: how much a control,
held for some frames, would tell the hypotheses apart at a state of a real flight.

    python -m cffdi.ei_controls --out out/ei [--frames 1 5] [--repeats 8] [--torque 0.01]

For each severe case and the fault-free flight it flies the scenario without FDI to
``--after`` seconds past the fault's onset (the fault-free flight to the same time) and takes
the EKF belief there. For each control of the paper's admissible set {0, ±u x_C, ±u z_C}, held
for each of ``--frames``, the belief is propagated by the filter's prediction through all but
the last frame (CounterfactualSampler.predict_belief) and the C++ Diagnoser scores the last:
EI(u | δ_j) per fault and EI_w with equal weights, against the ED at that control. Repeats with
other seeds give the Monte Carlo spread. Writes ``OUT/ei_controls.csv`` and
``OUT/ei_controls.png``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from cffdi._core import Rng
from cffdi.diagnosis import make_diagnoser
from cffdi.episode import FdiStepInput, run_episode
from cffdi.errors import CffdiError
from cffdi.outputs import write_rows
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

REPO = Path(__file__).resolve().parents[2]
CASES = (
    "case1_dynamic_scene_severe",
    "case2_sensor_damage_severe",
    "case3_visually_deprived_severe",
    "fault_free",
)
FAULTS = ("dynamic_scene", "sensor_damage", "visually_deprived")


def controls(torque_nm: float) -> dict[str, NDArray[np.float64]]:
    """The paper's admissible set, by name."""
    u = float(torque_nm)
    return {
        "0": np.zeros(3),
        "+x": np.array([u, 0.0, 0.0]),
        "-x": np.array([-u, 0.0, 0.0]),
        "+z": np.array([0.0, 0.0, u]),
        "-z": np.array([0.0, 0.0, -u]),
    }


def belief_at(sim: Simulation, t: float) -> FdiStepInput:
    """What the FDI receives at the first step at or after t of the flight without FDI."""
    seen: list[FdiStepInput] = []
    run_episode(sim, seed=0, progress=False, on_fdi_step=seen.append)
    for step in seen:
        if step.t >= t - 1e-9:
            return step
    raise CffdiError(f"{sim.scenario.name!r} has no FDI step at or after {t:g} s")


def fault_ei(
    sim: Simulation, step: FdiStepInput, torque: NDArray[np.float64], frames: int, seed: int
) -> NDArray[np.float64]:
    """EI(u | δ_j), j = 1..M, of `torque` held for `frames` frames from the step's belief."""
    diagnoser = make_diagnoser(sim)
    x, p = diagnoser.sampler.predict_belief(
        step.belief, step.covariance, np.tile(torque, (frames - 1, 1))
    )
    result = diagnoser.step(x, p, torque, step.r, sim.sun_direction, Rng(seed))
    return np.asarray(result.fault_ei)


def sweep(
    frames: Sequence[int], repeats: int, torque_nm: float, after_s: float
) -> list[dict[str, object]]:
    rows: list[dict[str, object]] = []
    for case in CASES:
        sim = build_simulation(load_scenario(REPO / "scenarios" / f"{case}.toml"))
        onset = sim.scenario.fault.onset_s if sim.scenario.fault.kind != "none" else 1.5
        step = belief_at(sim, onset + after_s)
        for name, u in controls(torque_nm).items():
            for k in frames:
                ei = np.array([fault_ei(sim, step, u, k, seed) for seed in range(repeats)])
                weighted = ei.mean(axis=1)
                rows.append(
                    {
                        "case": case,
                        "control": name,
                        "frames": k,
                        "ei_w": float(weighted.mean()),
                        "ei_w_sd": float(weighted.std(ddof=1)) if repeats > 1 else 0.0,
                        **{
                            f"ei_{f}": float(v)
                            for f, v in zip(FAULTS, ei.mean(axis=0), strict=True)
                        },
                        **{
                            f"ei_{f}_sd": float(v) if repeats > 1 else 0.0
                            for f, v in zip(
                                FAULTS, ei.std(axis=0, ddof=min(1, repeats - 1)), strict=True
                            )
                        },
                    }
                )
    return rows


def plot(rows: Sequence[dict[str, object]], path: Path) -> Path:
    """A panel per case and horizon: EI(u | δ_j) of each fault per control, ±1 sd, log scale.

    Per fault rather than EI_w: with the measured test noise the stuck pixels' term is orders
    of magnitude above the others and would hide how the controls move them."""
    frames = sorted({int(r["frames"]) for r in rows})
    names = list(dict.fromkeys(str(r["control"]) for r in rows))
    fig, axes = plt.subplots(
        len(frames),
        len(CASES),
        figsize=(3.6 * len(CASES), 2.9 * len(frames)),
        dpi=110,
        sharey=True,
        squeeze=False,
    )
    width = 0.8 / len(FAULTS)
    for row_axes, k in zip(axes, frames, strict=True):
        for ax, case in zip(row_axes, CASES, strict=True):
            mine = [r for r in rows if r["case"] == case and r["frames"] == k]
            for j, fault in enumerate(FAULTS):
                x = np.arange(len(mine)) + (j - (len(FAULTS) - 1) / 2) * width
                ax.bar(
                    x,
                    [float(r[f"ei_{fault}"]) for r in mine],
                    width,
                    yerr=[float(r[f"ei_{fault}_sd"]) for r in mine],
                    label=f"EI(u | {fault})",
                    capsize=2,
                )
            ax.set_yscale("log")
            ax.set_xticks(range(len(names)), names)
            ax.set_title(
                f"{case.replace('_severe', '').replace('_', ' ')}, held {k} frame"
                f"{'s' if k > 1 else ''}",
                fontsize=9,
            )
            ax.grid(alpha=0.3, axis="y")
        row_axes[0].set_ylabel("EI [nats]")
    for ax in axes[-1]:
        ax.set_xlabel("control (torque about the camera axis)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Effective Information of the admissible controls at a state of each flight")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cffdi.ei_controls", description=__doc__)
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--frames", type=int, nargs="+", default=[1, 5], help="horizons, frames")
    parser.add_argument("--repeats", type=int, default=8, help="Monte Carlo repetitions")
    parser.add_argument("--torque", type=float, default=0.01, help="admissible torque u, N m")
    parser.add_argument("--after", type=float, default=0.3, help="seconds after the onset")
    args = parser.parse_args(argv)
    if args.repeats < 1 or min(args.frames) < 1:
        parser.error("--repeats and every --frames must be at least 1")
    try:
        rows = sweep(args.frames, args.repeats, args.torque, args.after)
    except CffdiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    for row in rows:
        print(
            f"{row['case']:>32} {row['control']:>3} x{row['frames']:<3} "
            f"EI_w {row['ei_w']:7.1f} +- {row['ei_w_sd']:5.1f}"
        )
    for written in (
        write_rows(rows, args.out / "ei_controls.csv"),
        plot(rows, args.out / "ei_controls.png"),
    ):
        print(f"  wrote {written}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
