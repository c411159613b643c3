"""Plots of an episode: what a person looks at first after a run."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: the CLI runs headless on CI and on servers

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from cffdi.episode import EpisodeResult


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
    """Pointing error, commanded torque and body rates against time."""
    t = result.column("t_s")
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), dpi=110, sharex=True)
    pointing = np.maximum(result.column("pointing_error_deg"), 1e-6)
    axes[0].semilogy(t, pointing, color="tab:blue")
    axes[0].set_ylabel("pointing error [deg]")
    for axis, color in zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True):
        axes[1].plot(t, 1e3 * result.column(f"torque_{axis}_nm"), color=color, label=axis)
        axes[2].plot(t, 1e3 * result.column(f"omega_{axis}_rad_s"), color=color, label=axis)
    axes[1].set_ylabel("torque [mN m]")
    axes[2].set_ylabel("body rate [mrad/s]")
    axes[2].set_xlabel("time [s]")
    axes[1].legend(loc="upper right", ncols=3, fontsize=8)
    summary = result.summary
    fig.suptitle(
        f"{summary['scenario']} - method {summary['method']} - seed {summary['seed']}", fontsize=10
    )
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
