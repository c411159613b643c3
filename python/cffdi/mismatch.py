"""PF against a world that is not its own model: the isolation accuracy as each of the truth's
mismatch knobs (the scenario's ``mismatch`` section, faults.h's FaultVariant) moves away from
the hypotheses' generator, on the paper's severe cases.

    python -m cffdi.mismatch --out out/mismatch [--seeds 20] [--workers N]

writes one scenario file per knob value into ``OUT/scenarios`` and flies them with
``cffdi campaign``'s machinery (so a rerun flies only what is missing), then ``OUT/mismatch.csv``
and ``OUT/mismatch.png``: per knob, the share of flights isolated within 0.4 s of onset and the
share whose final isolated fault is the true one.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from cffdi.campaign import run_campaign
from cffdi.errors import CffdiError
from cffdi.outputs import write_rows
from cffdi.scenario import load_scenario
from cffdi.scenario.docs import to_toml
from cffdi.scenario.load import with_overrides

REPO = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Knob:
    """One mismatch key, the severe case it acts on, and the values it is swept over."""

    key: str
    label: str
    case: str
    values: tuple[float | str, ...]


KNOBS = (
    Knob(
        "spin_axis_tilt_deg",
        "spin-axis tilt [deg]",
        "case1_dynamic_scene_severe",
        (0.0, 10.0, 20.0, 30.0),
    ),
    Knob(
        "stuck_jitter_px",
        "stuck-pixel jitter [px]",
        "case2_sensor_damage_severe",
        (0.0, 0.1, 0.25, 0.5),
    ),
    Knob(
        "stuck_cluster_px",
        "stuck-pixel cluster radius [px] (0: spread)",
        "case2_sensor_damage_severe",
        (0.0, 20.0, 5.0, 2.0),
    ),
    Knob(
        "window_shape",
        "brightness window",
        "case3_visually_deprived_severe",
        ("both", "dark", "bright"),
    ),
)


def _variant_name(knob: Knob, value: float | str) -> str:
    text = value if isinstance(value, str) else f"{value:g}".replace(".", "p")
    return f"{knob.case}_mismatch_{knob.key}_{text}"


def write_scenarios(out: Path) -> dict[str, tuple[Knob, float | str]]:
    """One scenario file per knob value under ``out``; returns name -> (knob, value)."""
    out.mkdir(parents=True, exist_ok=True)
    made: dict[str, tuple[Knob, float | str]] = {}
    for knob in KNOBS:
        base = load_scenario(REPO / "scenarios" / f"{knob.case}.toml")
        for value in knob.values:
            name = _variant_name(knob, value)
            scenario = with_overrides(base, {"name": name, f"mismatch.{knob.key}": value})
            (out / f"{name}.toml").write_text(to_toml(scenario, comments=False), encoding="utf-8")
            made[name] = (knob, value)
    return made


def sweep(
    out: Path, seeds: Sequence[int], *, workers: int | None = None, progress: bool | None = None
) -> list[dict[str, object]]:
    """Fly PF on every knob value and seed; one row per knob value."""
    made = write_scenarios(out / "scenarios")
    result = run_campaign(
        [out / "scenarios" / f"{name}.toml" for name in made],
        ["passive"],
        list(seeds),
        out / "campaign",
        workers=workers,
        progress=progress,
    )
    rows = []
    for name, (knob, value) in made.items():
        mine = [r for r in result.rows if r["scenario"] == name]
        rows.append(
            {
                "knob": knob.key,
                "value": value,
                "case": knob.case,
                "flights": len(mine),
                "within_0_4_s": sum(r["within_0_4_s"] == "True" for r in mine) / len(mine),
                "correct_at_end": sum(r["isolated_fault"] == r["true_fault"] for r in mine)
                / len(mine),
            }
        )
    return rows


def plot(rows: Sequence[dict[str, object]], path: Path) -> Path:
    """One panel per knob: the two shares against the knob's values, the model's value first."""
    fig, axes = plt.subplots(1, len(KNOBS), figsize=(3.6 * len(KNOBS), 3.2), dpi=110, sharey=True)
    for ax, knob in zip(axes, KNOBS, strict=True):
        mine = [r for r in rows if r["knob"] == knob.key]
        labels = [str(r["value"]) for r in mine]
        x = range(len(mine))
        ax.plot(x, [r["within_0_4_s"] for r in mine], "o-", label="within 0.4 s")
        ax.plot(x, [r["correct_at_end"] for r in mine], "s--", label="correct at the end")
        ax.set_xticks(list(x), labels)
        ax.set_xlabel(knob.label)
        ax.set_title(knob.case.split("_")[0] + ": " + knob.key, fontsize=9)
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("share of flights (PF)")
    axes[0].legend(fontsize=8, loc="lower left")
    n = int(rows[0]["flights"])
    fig.suptitle(f"PF against mismatched truths, {n} flights per point (first point: no mismatch)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cffdi.mismatch", description=__doc__)
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--seeds", type=int, default=20, help="flights per knob value")
    parser.add_argument("--workers", type=int, default=None, help="local processes")
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None, help="progress bar"
    )
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, got {args.seeds}")
    try:
        rows = sweep(args.out, range(args.seeds), workers=args.workers, progress=args.progress)
    except CffdiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for row in rows:
        print(
            f"{row['knob']:>20} = {row['value']!s:>6}: within 0.4 s {row['within_0_4_s']:.2f}, "
            f"correct at the end {row['correct_at_end']:.2f} ({row['flights']} flights)"
        )
    for path in (
        write_rows(rows, args.out / "mismatch.csv"),
        plot(rows, args.out / "mismatch.png"),
    ):
        print(f"  wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
