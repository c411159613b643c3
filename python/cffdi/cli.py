"""The ``cffdi`` command line: ``cffdi run`` flies an episode, ``cffdi campaign`` flies many
into one resumable results table, ``cffdi validate`` checks scenario files, ``cffdi
distributions`` draws the reliability-test distributions of two views (the paper's Fig. 3),
``cffdi calibrate`` measures how well the counterfactual model's predictions fit the pipeline.
Exit status 0 on success, 1 on a bad scenario, a failed run or a file that cannot be written
(one line on stderr, never a traceback), 2 on bad usage, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cffdi.errors import CffdiError
from cffdi.interrupts import sigint_deferred


def _add_set(parser: argparse.ArgumentParser, where: str) -> None:
    parser.add_argument(
        "--set",
        nargs="+",
        action="extend",
        default=[],
        metavar="KEY=VALUE",
        help=f"override a scenario key{where} (a TOML value, e.g. fdi.tau=1e4"
        " fault.onset_s=2.7; repeated --set flags add up); the overrides join the scenario's"
        " name in the results",
    )


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cffdi", description="Counterfactual fault diagnosis for robot perception."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run one closed-loop episode of a scenario")
    run.add_argument("scenario", type=Path, help="scenario TOML file")
    run.add_argument(
        "--method",
        default="none",
        help="FDI method: none, passive (PF), threshold (FB), active (AF: the MCTS planner) or"
        " random (AB: random admissible perturbations)",
    )
    run.add_argument("--seed", type=int, default=None, help="seed (default: the scenario's)")
    run.add_argument("--out", required=True, help="output directory")
    run.add_argument("--no-plots", action="store_true", help="skip the images and plots")
    _add_set(run, "")
    run.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar (default: on a terminal only)",
    )

    campaign = sub.add_parser(
        "campaign",
        help="run episodes over scenarios x methods x seeds into one results table (resumable)",
    )
    campaign.add_argument("scenarios", type=Path, nargs="+", help="scenario TOML files")
    campaign.add_argument(
        "--methods",
        nargs="+",
        default=["passive", "threshold"],
        help="FDI methods: passive (PF), threshold (FB), active (AF), random (AB)"
        " (default: passive threshold)",
    )
    campaign.add_argument(
        "--seeds", type=int, default=10, help="number of seeds per scenario and method"
    )
    campaign.add_argument("--seed-start", type=int, default=0, help="first seed (default 0)")
    campaign.add_argument("--out", required=True, help="output directory")
    _add_set(campaign, " in every scenario")
    where = campaign.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local processes (default: CPUs)")
    where.add_argument(
        "--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786"
    )
    campaign.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar (default: on a terminal only)",
    )

    validate = sub.add_parser("validate", help="check scenario files and name every bad key")
    validate.add_argument("scenarios", type=Path, nargs="+", help="scenario TOML files")

    dist = sub.add_parser(
        "distributions", help="plot p(r | x, do(delta_j)) for two views (the paper's Fig. 3)"
    )
    dist.add_argument("scenario", type=Path, help="scenario TOML file")
    dist.add_argument("--out", required=True, help="output PNG file")
    dist.add_argument("--samples", type=int, default=300, help="draws per fault and view")
    dist.add_argument("--seed", type=int, default=0, help="seed of the draws")
    dist.add_argument(
        "--severity", type=float, default=1.0, help="fault severity in [0, 1] (default severe)"
    )

    cal = sub.add_parser(
        "calibrate",
        help="coverage and PIT of the observed r under the counterfactual model's predictions",
    )
    cal.add_argument("scenario", type=Path, help="scenario TOML file")
    cal.add_argument("--seeds", type=int, default=20, help="number of seeds (default 20)")
    cal.add_argument("--seed-start", type=int, default=0, help="first seed (default 0)")
    cal.add_argument("--out", required=True, help="output directory")
    cal.add_argument("--workers", type=int, default=1, help="local processes (default 1)")
    _add_set(cal, "")
    cal.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar (default: on a terminal only)",
    )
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


def _overrides(command: str, pairs: Sequence[str]) -> dict[str, Any] | None:
    """--set's KEY=VALUE pairs, or None after a one-line message when one is not a pair."""
    from cffdi.scenario import parse_overrides

    try:
        return parse_overrides(pairs)
    except CffdiError as exc:
        print(f"cffdi {command}: --set: {exc}", file=sys.stderr)
        return None


def _out_problems(text: str, *, file_suffix: str | None = None) -> list[str]:
    """What is wrong with an --out, checked (and its directory created) before any work."""
    from cffdi.calibration_report import output_dir

    if not text.strip():
        return ["--out must not be empty"]
    out = Path(text)
    if file_suffix is not None:
        if out.suffix.lower() != file_suffix:
            return [f"--out must name a {file_suffix} file, got {text}"]
        if out.is_dir():
            return [f"--out {out} is a directory, not a {file_suffix} file"]
        out = out.parent
    try:
        output_dir(out)
    except CffdiError as exc:
        return [f"--{exc}"]
    return []


def _usage(command: str, problems: Sequence[str]) -> int | None:
    """Print the usage problems; 2 if there were any."""
    for line in problems:
        print(f"cffdi {command}: {line}", file=sys.stderr)
    return 2 if problems else None


def _distributions(args: argparse.Namespace) -> int:
    import numpy as np

    from cffdi.distributions import fault_distributions
    from cffdi.plots import plot_distributions
    from cffdi.scenario import load_scenario
    from cffdi.simulation import build_simulation

    problems = ["--samples must be at least 2"] if args.samples < 2 else []
    status = _usage("distributions", problems or _out_problems(args.out, file_suffix=".png"))
    if status is not None:
        return status
    base = load_scenario(args.scenario)
    view1 = build_simulation(base)
    # View 2: a quarter orbit on, looking 10 degrees off the centre, so the scene differs.
    phase = base.orbit.phase_deg + 90.0
    view2 = build_simulation(
        base.with_overrides(
            {
                "orbit.phase_deg": phase - 360.0 if phase > 360.0 else phase,
                "spacecraft.initial_pointing_error_deg": 10.0,
            }
        ),
        shape=view1.shape,
    )
    views, titles = [], []
    for i, sim in enumerate((view1, view2)):
        views.append(
            fault_distributions(sim, sim.initial_state, args.severity, args.samples, args.seed)
        )
        titles.append(f"view {i + 1}")
    path = plot_distributions(views, titles, Path(args.out))
    for title, samples in zip(titles, views, strict=True):
        for fault, r in samples.items():
            means = " ".join(f"{m:.3f}" for m in np.mean(r, axis=0))
            print(f"{title} {fault:>17}: mean r = {means}")
    print(f"  wrote {path}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from cffdi.episode import METHODS, run_episode
    from cffdi.outputs import write_outputs
    from cffdi.scenario import load_scenario, with_named_overrides
    from cffdi.simulation import build_simulation

    problems = [] if args.method in METHODS else [f"--method must be one of {', '.join(METHODS)}"]
    status = _usage("run", problems or _out_problems(args.out))
    if status is not None:
        return status
    overrides = _overrides("run", args.set)
    if overrides is None:
        return 2
    out = Path(args.out)
    scenario = with_named_overrides(load_scenario(args.scenario), overrides)
    sim = build_simulation(scenario)
    result = run_episode(sim, method=args.method, seed=args.seed, progress=args.progress)
    files = write_outputs(result, out)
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
            save_view(frame.image, out / "view.png", f"{scenario.name}: first frame, t = 0 s")
        )
        files.append(plot_episode(result, out / "episode.png"))
    s = result.summary
    print(
        f"{s['scenario']} ({s['mode']}, fault {s['true_fault']}): {s['frames']} frames over "
        f"{s['duration_s']:.1f} s, PnP success {100 * s['pnp_success_rate']:.1f}%, "
        f"position error rms {s['position_error_rms_m']:.3f} m, attitude error rms "
        f"{s['attitude_error_rms_deg']:.4f} deg, pointing error rms "
        f"{s['pointing_error_rms_deg']:.4f} deg"
    )
    if s["method"] != "none":
        print(f"  {_diagnosis_line(s)}")
    for path in files:
        print(f"  wrote {path}")
    return 0


def _diagnosis_line(s: dict[str, Any]) -> str:
    """What the FDI concluded, in one line: detection, isolation and the final weights."""
    detected = s["detected_at_s"]
    isolated = s["isolated_at_s"]
    weights = ", ".join(f"{k} {v:.3f}" for k, v in s["final_weights"].items())
    return (
        f"{s['method']}: "
        + ("no fault declared" if detected is None else f"fault declared at {detected:.1f} s")
        + f", isolated {s['isolated_fault']}"
        + ("" if isolated is None else f" (right from {isolated:.1f} s on)")
        + f"; final weights {weights}"
    )


def _campaign_usage(args: argparse.Namespace, methods: Sequence[str]) -> list[str]:
    """What is wrong with the campaign's arguments, one line each."""
    problems = [
        f"--methods: {m!r} is not one of {', '.join(methods)}"
        for m in args.methods
        if m not in methods
    ]
    if args.seeds < 1:
        problems.append(f"--seeds must be at least 1, got {args.seeds}")
    if args.seed_start < 0:
        problems.append(f"--seed-start must be at least 0, got {args.seed_start}")
    if args.workers is not None and args.workers < 1:
        problems.append(f"--workers must be at least 1, got {args.workers}")
    return problems


def _campaign(args: argparse.Namespace) -> int:
    from cffdi.campaign import CAMPAIGN_METHODS, run_campaign
    from cffdi.campaign_results import format_table

    problems = _campaign_usage(args, CAMPAIGN_METHODS)
    status = _usage("campaign", problems or _out_problems(args.out))
    if status is not None:
        return status
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    overrides = _overrides("campaign", args.set)
    if overrides is None:
        return 2
    try:
        result = run_campaign(
            args.scenarios,
            args.methods,
            seeds,
            Path(args.out),
            workers=args.workers,
            scheduler=args.scheduler,
            progress=args.progress,
            overrides=overrides,
        )
    except KeyboardInterrupt:
        print(
            f"cffdi campaign: interrupted; the finished episodes are kept in "
            f"{Path(args.out) / 'results.csv'}, and the same command flies the rest",
            file=sys.stderr,
        )
        return 130
    print(
        f"{len(result.rows)} episodes: {len(result.ran)} run now, "
        f"{len(result.rows) - len(result.ran)} already in {result.files[0]}"
    )
    print(format_table(result.table))
    for path in result.files:
        print(f"  wrote {path}")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from cffdi.calibration import calibrate
    from cffdi.calibration_report import format_table, write_calibration
    from cffdi.scenario import load_scenario, with_named_overrides

    problems = []
    if args.seeds < 1:
        problems.append(f"--seeds must be at least 1, got {args.seeds}")
    if args.seed_start < 0:
        problems.append(f"--seed-start must be at least 0, got {args.seed_start}")
    if args.workers < 1:
        problems.append(f"--workers must be at least 1, got {args.workers}")
    # Checked before any episode flies, so a bad --out costs nothing.
    status = _usage("calibrate", problems or _out_problems(args.out))
    if status is not None:
        return status
    overrides = _overrides("calibrate", args.set)
    if overrides is None:
        return 2
    scenario = with_named_overrides(load_scenario(args.scenario), overrides)
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    result = calibrate(scenario, seeds, workers=args.workers, progress=args.progress)
    files = write_calibration(result, Path(args.out))
    print(format_table(result))
    for path in files:
        print(f"  wrote {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``cffdi`` command."""
    args = _parser().parse_args(argv)
    try:
        return _dispatch(args)
    except CffdiError as exc:
        print(f"cffdi {args.command}: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # The reader of stdout left (`cffdi ... | head`): what is still buffered goes nowhere,
        # so that the interpreter's last flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        print(f"cffdi {args.command}: standard output was closed", file=sys.stderr)
        return 1
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"cffdi {args.command}: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"cffdi {args.command}: interrupted", file=sys.stderr)
        return 130


# What each command imports: loaded with Ctrl-C deferred (cffdi.interrupts says why).
_MODULES = {
    "validate": ("cffdi.scenario",),
    "distributions": ("cffdi.distributions", "cffdi.plots", "cffdi.calibration_report"),
    "campaign": ("cffdi.campaign", "cffdi.calibration_report", "cffdi.plots"),
    "calibrate": ("cffdi.calibration", "cffdi.calibration_report", "cffdi.calibration_plot"),
    "run": ("cffdi.episode", "cffdi.outputs", "cffdi.plots", "cffdi.calibration_report"),
}


def _dispatch(args: argparse.Namespace) -> int:
    with sigint_deferred():
        for module in _MODULES[args.command]:
            importlib.import_module(module)
    if args.command == "validate":
        return _validate(args.scenarios)
    if args.command == "distributions":
        return _distributions(args)
    if args.command == "campaign":
        return _campaign(args)
    if args.command == "calibrate":
        return _calibrate(args)
    return _run(args)


if __name__ == "__main__":
    raise SystemExit(main())
