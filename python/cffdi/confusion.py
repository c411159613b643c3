"""Confusion matrices of a campaign: per severity and method, how often each true fault ended
isolated as each fault mode (the last isolated fault of an episode, "none" included).

Written by ``cffdi campaign`` as ``confusion.csv`` (severity, method, true_fault,
isolated_fault, episodes) and ``confusion.png`` (one matrix per severity and method, rows the
true fault, each row's shares summing to 1).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from cffdi.campaign_results import Row
from cffdi.outputs import write_rows
from cffdi.scenario.perception import FAULT_NAMES

SEVERITIES = ("severe", "mild", "custom", "none")
SHORT = {"none": "δ0", "dynamic_scene": "δ1", "sensor_damage": "δ2", "visually_deprived": "δ3"}


def _groups(rows: Sequence[Row]) -> list[tuple[str, str]]:
    """(severity, method) pairs present, fault-free flights counted under every severity."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    severities = [
        s for s in SEVERITIES if s != "none" and any(r["severity"] == s for r in rows)
    ] or ["none"]
    return [(s, m) for s in severities for m in methods]


def _rows_of(rows: Sequence[Row], severity: str, method: str) -> list[Row]:
    # Fault-free flights have no severity: their row of every matrix is the same flights.
    return [r for r in rows if r["method"] == method and r["severity"] in (severity, "none")]


def confusion_counts(rows: Sequence[Row], severity: str, method: str) -> np.ndarray:
    """Episodes per (true fault, isolated fault), in FAULT_NAMES order."""
    counts = Counter(
        (r["true_fault"], r["isolated_fault"]) for r in _rows_of(rows, severity, method)
    )
    return np.array([[counts[(t, i)] for i in FAULT_NAMES] for t in FAULT_NAMES], dtype=int)


def write_confusion(rows: Sequence[Row], out: Path) -> list[Path]:
    """confusion.csv and confusion.png of a campaign's rows into `out`."""
    if not rows:
        return []
    groups = _groups(rows)
    table = [
        {
            "severity": severity,
            "method": method,
            "true_fault": truth,
            "isolated_fault": isolated,
            "episodes": int(count),
        }
        for severity, method in groups
        for truth, counts in zip(FAULT_NAMES, confusion_counts(rows, severity, method), strict=True)
        for isolated, count in zip(FAULT_NAMES, counts, strict=True)
    ]
    return [write_rows(table, out / "confusion.csv"), _plot(rows, groups, out / "confusion.png")]


def _plot(rows: Sequence[Row], groups: list[tuple[str, str]], path: Path) -> Path:
    severities = list(dict.fromkeys(s for s, _ in groups))
    methods = list(dict.fromkeys(m for _, m in groups))
    fig, axes = plt.subplots(
        len(severities),
        len(methods),
        figsize=(2.9 * len(methods), 2.7 * len(severities)),
        dpi=110,
        squeeze=False,
    )
    labels = [SHORT[f] for f in FAULT_NAMES]
    for i, severity in enumerate(severities):
        for j, method in enumerate(methods):
            ax = axes[i, j]
            counts = confusion_counts(rows, severity, method)
            totals = counts.sum(axis=1, keepdims=True)
            shares = np.divide(counts, totals, out=np.zeros(counts.shape), where=totals > 0)
            ax.imshow(shares, cmap="Blues", vmin=0.0, vmax=1.0)
            for (t, k), count in np.ndenumerate(counts):
                if totals[t, 0]:
                    colour = "white" if shares[t, k] > 0.6 else "black"
                    ax.text(k, t, str(count), ha="center", va="center", fontsize=8, color=colour)
            ax.set_xticks(range(len(labels)), labels)
            ax.set_yticks(range(len(labels)), labels)
            ax.set_title(f"{method}, {severity}", fontsize=9)
            if j == 0:
                ax.set_ylabel("true fault")
            if i == len(severities) - 1:
                ax.set_xlabel("isolated at the end")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
