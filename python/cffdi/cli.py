"""The ``cffdi`` command line: ``cffdi run`` flies an episode, ``cffdi validate`` checks
scenario files. Exit status 0 on success, 1 on a bad scenario or a failed run, 2 on bad usage.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from cffdi.errors import CffdiError


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cffdi", description="Counterfactual fault diagnosis for robot perception."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run one closed-loop episode of a scenario")
    run.add_argument("scenario", type=Path, help="scenario TOML file")
    run.add_argument("--method", default="none", help="FDI method (none)")
    run.add_argument("--seed", type=int, default=None, help="seed (default: the scenario's)")
    run.add_argument("--out", type=Path, required=True, help="output directory")
    run.add_argument("--no-plots", action="store_true", help="skip the images and plots")
    run.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar (default: on a terminal only)",
    )

    validate = sub.add_parser("validate", help="check scenario files and name every bad key")
    validate.add_argument("scenarios", type=Path, nargs="+", help="scenario TOML files")
    return parser


def _validate(paths: Sequence[Path]) -> int:
    from cffdi.scenario import validate_file

    status = 0
    for path in paths:
        problems = validate_file(path)
        if problems:
            status = 1
            print(f"{path}: {len(problems)} problem(s)", file=sys.stderr)
            for line in problems:
                print(f"  {line}", file=sys.stderr)
        else:
            print(f"{path}: ok")
    return status


def _run(args: argparse.Namespace) -> int:
    from cffdi.episode import METHODS, run_episode, write_outputs
    from cffdi.scenario import load_scenario
    from cffdi.simulation import build_simulation

    if args.method not in METHODS:
        print(f"cffdi run: --method must be one of {', '.join(METHODS)}", file=sys.stderr)
        return 2
    scenario = load_scenario(args.scenario)
    sim = build_simulation(scenario)
    result = run_episode(sim, method=args.method, seed=args.seed, progress=args.progress)
    files = write_outputs(result, args.out)
    if not args.no_plots:
        from cffdi.plots import plot_episode, save_view

        frame = sim.renderer.render(
            sim.initial_state[0:3],
            sim.initial_state[6:10],
            sim.sun_direction,
            gain=scenario.camera.gain,
            with_points=False,
        )
        files.append(
            save_view(frame.image, args.out / "view.png", f"{scenario.name}: first frame, t = 0 s")
        )
        files.append(plot_episode(result, args.out / "episode.png"))
    s = result.summary
    print(
        f"{s['scenario']}: {s['frames']} frames over {s['duration_s']:.1f} s, "
        f"pointing error rms {s['pointing_error_rms_deg']:.4f} deg, "
        f"tracking error rms {s['tracking_error_rms']:.2e}"
    )
    for path in files:
        print(f"  wrote {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``cffdi`` command."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "validate":
            return _validate(args.scenarios)
        return _run(args)
    except CffdiError as exc:
        print(f"cffdi {args.command}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
