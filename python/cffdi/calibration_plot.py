"""pit.png: per test, the PIT histograms of the fault-free steps under δ0 and of the steps after
onset under the true fault's hypothesis, for both predictive distributions."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: the CLI runs headless on CI and on servers

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from cffdi.calibration import KINDS, SEGMENTS, Calibration, Score
from cffdi.episode import TESTS
from cffdi.pit import NOMINAL_COVERAGE, PIT_BINS
from cffdi.plots import FAULT_COLOURS, TEST_NAMES

SEGMENT_LABELS = {"fault_free": "fault-free", "after_onset": "after onset"}
KIND_TITLES = {"draws": "draws", "predictive": "predictive (+ eps_r)"}


def plot_pit(calibration: Calibration, path: Path) -> Path:
    """One row per predictive kind, one panel per test; a flat histogram is a calibrated model.

    The dashed line is the uniform density; a U shape means the prediction is too narrow (or
    biased), a hump too wide, a slope a shift. The title holds each segment's coverage of the
    central 90 % interval.
    """
    references = {
        (s.segment, s.test, s.kind): s for s in calibration.scores if s.reference and s.steps
    }
    fig, axes = plt.subplots(
        len(KINDS), len(TESTS), figsize=(3.1 * len(TESTS), 3.0 * len(KINDS) + 0.8), dpi=100
    )
    edges = np.linspace(0.0, 1.0, PIT_BINS + 1)
    peak = 2.0
    for row, kind in enumerate(KINDS):
        for j, test in enumerate(TESTS):
            ax = axes[row, j]
            covers = []
            for segment in SEGMENTS:
                s = references.get((segment, test, kind))
                if s is None:
                    continue
                covers.append(_cover_text(segment, s))
                if "constant" in s.flags:
                    continue
                density = np.asarray(s.histogram) * PIT_BINS
                peak = max(peak, float(np.max(density)))
                ax.stairs(density, edges, color=_colour(calibration, segment), lw=1.8)
            if covers and all("constant" in c for c in covers):
                ax.text(0.5, 0.5, "constant", ha="center", va="center", transform=ax.transAxes)
            ax.axhline(1.0, color="k", ls="--", lw=1.0)
            ax.set_xlim(0.0, 1.0)
            name = TEST_NAMES[j] if j < len(TEST_NAMES) else test
            ax.set_title(f"{KIND_TITLES[kind]}: {name}\n" + "\n".join(covers), fontsize=8.5)
            ax.grid(alpha=0.3)
            if row == len(KINDS) - 1:
                ax.set_xlabel("PIT")
        axes[row, 0].set_ylabel("density")
    for ax in axes.ravel():
        ax.set_ylim(0.0, 1.1 * peak)
    handles = [
        Line2D(
            [], [], color=_colour(calibration, segment), lw=1.8, label=_legend(calibration, segment)
        )
        for segment in SEGMENTS
        if calibration.steps[segment]
    ]
    handles.append(Line2D([], [], color="k", ls="--", lw=1.0, label="uniform"))
    fig.legend(handles=handles, loc="upper right", fontsize=9, ncols=len(handles))
    seeds = calibration.seeds
    fig.suptitle(
        f"{calibration.scenario.name}: PIT of the observed r' under the counterfactual model, "
        f"{len(seeds)} seed(s); coverage of the central {NOMINAL_COVERAGE:.0%} interval "
        "in the titles",
        fontsize=10,
        x=0.01,
        ha="left",
    )
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.95))
    fig.savefig(path)
    plt.close(fig)
    return path


def _colour(calibration: Calibration, segment: str) -> str:
    return FAULT_COLOURS.get(calibration.references[segment], "k")


def _legend(calibration: Calibration, segment: str) -> str:
    return (
        f"{SEGMENT_LABELS[segment]} vs {calibration.references[segment]} "
        f"({calibration.steps[segment]} steps)"
    )


def _cover_text(segment: str, s: Score) -> str:
    value = "constant" if "constant" in s.flags else f"cover {s.coverage:.2f}"
    return f"{SEGMENT_LABELS[segment]}: {value}"
