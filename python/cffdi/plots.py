"""Plots of an episode and of reliability-test distributions: what a person looks at first."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: the CLI runs headless on CI and on servers

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray
from scipy.stats import gaussian_kde

from cffdi.episode import TESTS, EpisodeResult

FAULT_COLOURS = {
    "none": "tab:green",
    "dynamic_scene": "tab:blue",
    "sensor_damage": "tab:red",
    "visually_deprived": "tab:orange",
}
TEST_NAMES = [
    "r1 features",
    "r2 stationary",
    "r3 ego motion",
    "r4 sharpness",
    "r5 flow",
    "r6 inter-frame",
]


def save_view(image: NDArray[np.uint8], path: Path, title: str = "") -> Path:
    """Save a rendered 8-bit frame with a title and pixel axes."""
    fig, ax = plt.subplots(figsize=(5.5, 5.5), dpi=120)
    ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
    ax.set_xlabel("u [px]")
    ax.set_ylabel("v [px]")
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_episode(result: EpisodeResult, path: Path) -> Path:
    """Estimation errors, reliability tests, feature counts, torque and, with an FDI method,
    the hypothesis weights and the isolated fault against time."""
    t = result.column("t_s")
    diagnosed = result.summary["method"] != "none"
    rows = 5 if diagnosed else 4
    fig, axes = plt.subplots(rows, 1, figsize=(8.5, 2.5 * rows), dpi=110, sharex=True)
    ax = axes[0]
    ax.plot(t, result.column("position_error_m"), color="tab:blue", label="position [m]")
    ax.plot(
        t, result.column("attitude_error_deg") * 100, color="tab:red", label="attitude [deg x 100]"
    )
    ax.set_ylabel("estimation error")
    ax.legend(loc="upper right", fontsize=8)
    r = result.reliability()
    for j, name in enumerate(TESTS):
        axes[1].plot(t, r[:, j], label=name)
    axes[1].set_ylabel("reliability r")
    axes[1].set_ylim(-0.02, 1.02)
    axes[1].legend(loc="upper right", ncols=6, fontsize=8)
    for name in ("detections", "associated", "inliers"):
        axes[2].plot(t, result.column(name), label=name)
    axes[2].set_ylabel("features")
    axes[2].legend(loc="upper right", ncols=3, fontsize=8)
    for axis, color in zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True):
        axes[3].plot(t, 1e3 * result.column(f"torque_{axis}_nm"), color=color, label=axis)
    axes[3].set_ylabel("torque [mN m]")
    axes[3].legend(loc="upper right", ncols=3, fontsize=8)
    if diagnosed:
        _plot_diagnosis(axes[4], result)
    axes[-1].set_xlabel("time [s]")
    summary = result.summary
    onset = summary.get("fault_onset_s")
    for ax in axes:
        ax.grid(alpha=0.3)
        if onset is not None:
            ax.axvline(onset, color="k", ls="--", lw=0.8)
    fault = (
        "no fault"
        if summary["true_fault"] == "none"
        else f"fault {summary['true_fault']} ({summary['severity']})"
    )
    fig.suptitle(
        f"{summary['scenario']} ({summary['mode']}): {fault}, method {summary['method']}, "
        f"seed {summary['seed']}",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _plot_diagnosis(ax: plt.Axes, result: EpisodeResult) -> None:
    """The faults' weights from the declaration on, and above them a band coloured by the
    isolated fault (grey: none), so that the weights and the verdict are never read on one axis.
    """
    t = result.column("t_s")
    declared = result.column("fdi_detected") > 0.5
    names = list(FAULT_COLOURS)
    for j, name in enumerate(names[1:], start=1):
        weight = np.where(declared, result.column(f"w{j}"), np.nan)
        ax.plot(t, weight, color=FAULT_COLOURS[name], label=f"w {name}")
    isolated = result.column("isolated")
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    for k in np.flatnonzero(~np.isnan(isolated)):
        name = names[int(isolated[k])]
        colour = "0.8" if name == "none" else FAULT_COLOURS[name]
        ax.axvspan(t[k], min(t[k] + step, t[-1]), ymin=0.9, ymax=1.0, color=colour, lw=0)
    ax.text(0.005, 0.95, "isolated", transform=ax.transAxes, fontsize=7, va="center", ha="left")
    ax.set_ylim(-0.05, 1.2)
    ax.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])
    ax.set_ylabel("weight (declared)")
    ax.legend(loc="center right", fontsize=7)


DENSITY_CEILING = 15.0  # a near-constant test is a spike; keep the others readable


def _density(ax: plt.Axes, samples: NDArray[np.float64], colour: str, label: str) -> float:
    """Draw one test's density; returns its peak (capped at the ceiling)."""
    grid = np.linspace(0.0, 1.0, 400)
    spread = float(np.std(samples))
    if spread < 1e-3:
        # A test (nearly) constant over every draw has no density to estimate: mark its value.
        ax.axvline(float(np.mean(samples)), color=colour, lw=2, label=label)
        return 0.0
    density = gaussian_kde(samples)(grid)
    ax.plot(grid, density, color=colour, label=label)
    return float(min(np.max(density), DENSITY_CEILING))


def plot_distributions(
    views: Sequence[Mapping[str, NDArray[np.float64]]], titles: Sequence[str], path: Path
) -> Path:
    """The paper's Fig. 3: per-test densities of r under each fault, one row per view.

    `views[i][fault]` is an (N, 6) array of normalised tests drawn under that fault.
    """
    fig, axes = plt.subplots(len(views), 6, figsize=(16, 3.2 * len(views)), dpi=100, squeeze=False)
    for row, (samples, title) in enumerate(zip(views, titles, strict=True)):
        for j in range(6):
            ax = axes[row, j]
            peak = max(
                [
                    _density(ax, r[:, j], FAULT_COLOURS.get(fault, "k"), fault)
                    for fault, r in samples.items()
                ]
            )
            ax.set_xlim(0.0, 1.0)
            ax.set_ylim(0.0, 1.1 * peak if peak > 0 else 1.0)
            ax.set_xlabel("r")
            ax.set_title(f"{title}: {TEST_NAMES[j]}", fontsize=9)
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("density")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_campaign(
    fractions: Mapping[str, Mapping[str, float]], path: Path, *, deadline_s: float
) -> Path:
    """Per scenario, one bar per method: the fraction of episodes isolated within `deadline_s`
    of onset (for a fault-free scenario, the fraction without a false alarm).

    `fractions[scenario][method]` is that fraction.
    """
    scenarios = list(fractions)
    methods = list(dict.fromkeys(m for per_method in fractions.values() for m in per_method))
    width = 0.8 / max(len(methods), 1)
    x = np.arange(len(scenarios))
    fig, ax = plt.subplots(figsize=(max(5.5, 1.5 * len(scenarios) + 2.5), 4.5), dpi=110)
    for i, method in enumerate(methods):
        values = [fractions[s].get(method, np.nan) for s in scenarios]
        ax.bar(x + (i - (len(methods) - 1) / 2) * width, values, width, label=method)
    ax.set_xticks(x, scenarios, rotation=15, ha="right", fontsize=8)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel(f"isolated within {deadline_s:g} s\n(fault-free: no alarm)")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(title="method", fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
