"""Kills `cffdi campaign` at random moments and checks that a rerun loses and repeats nothing.

Each round starts the command line in its own process group and, after a random delay, sends
one of: SIGINT to the group (Ctrl-C), SIGKILL to the main process, SIGKILL to the group. It
then checks that no process of the group is alive 10 s later (workers must die with the
campaign), that Ctrl-C exits with status 130 and one line on stderr (unless the campaign had
finished), and finally reruns the command to completion: results.csv must hold every episode
exactly once, each with the values of an uninterrupted run (wall-clock cells aside). A
results.csv truncated at every byte offset of its last row must likewise be read as the
finished rows and resumed to the same file.

    python scripts/campaign_interruptions.py --rounds 5 --seeds 4 --fly-every-offset

tests/python/test_campaign_interruptions.py runs one short round of each.
"""

from __future__ import annotations

import argparse
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cffdi.campaign import run_campaign
from cffdi.campaign_results import COLUMNS, TIMING_COLUMNS, appender, read_results

SCENARIO = """\
name = "interrupted"
[simulation]
duration_s = 2.5
[fault]
kind = "visually_deprived"
onset_s = 1.5
"""
METHODS = ("passive", "threshold")
KILLS = ("sigint-group", "sigkill-main", "sigkill-group")
ORPHAN_TIMEOUT_S = 10.0

Values = list[tuple[str, ...]]


def values(rows: list[dict[str, str]]) -> Values:
    """The rows in key order without their wall-clock cells."""
    kept = [c for c in COLUMNS if c not in TIMING_COLUMNS]
    return sorted(tuple(row[c] for c in kept) for row in rows)


def command(scenario: Path, seeds: int, out: Path) -> list[str]:
    return [
        sys.executable, "-m", "cffdi.cli", "campaign", str(scenario),
        "--methods", *METHODS, "--seeds", str(seeds), "--workers", "2",
        "--out", str(out), "--no-progress",
    ]  # fmt: skip


def alive_in_group(pgid: int) -> list[int]:
    """Processes of the group that still run (zombies are dead, whoever reaps them)."""
    alive = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[2]) == pgid and fields[0] not in "ZX":
            alive.append(int(entry.name))
    return alive


def interrupt(argv: list[str], kill: str, delay_s: float) -> list[str]:
    """Run `argv`, send `kill` after `delay_s`; the problems seen (none when all is well)."""
    proc = subprocess.Popen(
        argv, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(delay_s)
    if kill == "sigint-group":
        os.killpg(proc.pid, signal.SIGINT)
    elif kill == "sigkill-main":
        os.kill(proc.pid, signal.SIGKILL)
    else:
        os.killpg(proc.pid, signal.SIGKILL)
    out, err = proc.communicate(timeout=60)
    problems = []
    # Finished before the signal came: status 0, or killed by SIGINT while the interpreter
    # exits, after the campaign's last line (the signal's default action once Python has
    # given its handler back; a shell reads it as 130 too).
    finished = proc.returncode == 0 or (
        proc.returncode == -signal.SIGINT and out.rstrip().endswith("confusion.png")
    )
    if kill == "sigint-group" and proc.returncode == 130:
        if len(err.strip().splitlines()) != 1:
            problems.append(f"{kill} at {delay_s:.2f} s: stderr is not one line:\n{err}")
    elif kill == "sigint-group" and not finished:
        problems.append(f"{kill} at {delay_s:.2f} s: exit status {proc.returncode}:\n{err}")
    if "Traceback" in err:
        problems.append(f"{kill} at {delay_s:.2f} s: a traceback:\n{err}")
    deadline = time.monotonic() + ORPHAN_TIMEOUT_S
    while (left := alive_in_group(proc.pid)) and time.monotonic() < deadline:
        time.sleep(0.2)
    if left:
        problems.append(f"{kill} at {delay_s:.2f} s: processes {left} alive after 10 s")
        for pid in left:
            os.kill(pid, signal.SIGKILL)
    return problems


def check_results(out: Path, reference: Values, what: str) -> list[str]:
    rows = read_results(out / "results.csv")
    keys = [(r["scenario"], r["method"], r["seed"]) for r in rows]
    if len(keys) != len(set(keys)) or len(rows) != len(reference):
        return [f"{what}: {len(rows)} rows for {len(set(keys))} episodes, not {len(reference)}"]
    if values(rows) != reference:
        return [f"{what}: the values differ from an uninterrupted run"]
    return []


def kill_rounds(
    scenario: Path, seeds: int, work: Path, reference: Values, args: argparse.Namespace
) -> tuple[int, list[str]]:
    """Every kind of kill in each round, `args.kills` times into one directory, then a rerun."""
    rng = random.Random(args.seed)
    problems: list[str] = []
    kills = 0
    for round_ in range(args.rounds):
        for kill in KILLS:
            out = work / f"{kill}-{round_}"
            argv = command(scenario, seeds, out)
            for _ in range(args.kills):
                # From 1 s: a Ctrl-C while Python imports the cffdi package, before its command
                # line runs, is Python's own (a KeyboardInterrupt traceback).
                problems += interrupt(argv, kill, rng.uniform(1.0, args.max_delay))
                kills += 1
            done = subprocess.run(argv, capture_output=True, text=True, timeout=600)
            if done.returncode != 0:
                problems.append(f"{kill}: the rerun exited with {done.returncode}:\n{done.stderr}")
            problems += check_results(out, reference, f"{kill} round {round_}")
    return kills, problems


def truncations(
    scenario: Path, seeds: int, complete: Path, work: Path, fly_all: bool
) -> tuple[int, list[str]]:
    """results.csv cut at every offset of its last row: read as the finished rows and resumed
    to the same bytes; rerun as a campaign at every offset, or (`fly_all` false) at two: in
    the row's first cells and inside its last cell."""
    data = complete.read_bytes()
    start = data.rstrip(b"\n").rfind(b"\n") + 1
    last = read_results(complete)[-1]
    finished = read_results(complete)[:-1]
    problems: list[str] = []
    offsets = range(start, len(data))
    for offset in offsets:
        path = work / "cut" / "results.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data[:offset])
        if read_results(path) != finished:
            problems.append(f"offset {offset}: the finished rows are not read back")
        with appender(path) as append:
            append(last)
        if path.read_bytes() != data:
            problems.append(f"offset {offset}: resuming does not give the complete file")
    reference = values(read_results(complete))
    for offset in offsets if fly_all else [start + 5, len(data) - 3]:
        out = work / f"fly-{offset}"
        out.mkdir(parents=True)
        (out / "results.csv").write_bytes(data[:offset])
        result = run_campaign([scenario], METHODS, range(seeds), out, workers=1, progress=False)
        if len(result.ran) != 1:
            problems.append(f"offset {offset}: flew {len(result.ran)} episodes, not the cut one")
        problems += check_results(out, reference, f"offset {offset}")
    return len(offsets), problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3, help="rounds of each kill")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per method")
    parser.add_argument("--kills", type=int, default=2, help="kills before each rerun")
    parser.add_argument("--max-delay", type=float, default=5.0, help="latest kill moment [s]")
    parser.add_argument("--seed", type=int, default=0, help="seed of the kill moments")
    parser.add_argument("--fly-every-offset", action="store_true", help="rerun every cut")
    parser.add_argument("--work", type=Path, default=None, help="work directory (kept)")
    args = parser.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="cffdi-interruptions-"))
    scenario = work / "interrupted.toml"
    work.mkdir(parents=True, exist_ok=True)
    scenario.write_text(SCENARIO)
    complete = work / "uninterrupted"
    run_campaign([scenario], METHODS, range(args.seeds), complete, workers=2, progress=False)
    reference = values(read_results(complete / "results.csv"))
    kills, problems = kill_rounds(scenario, args.seeds, work, reference, args)
    cuts, more = truncations(
        scenario, args.seeds, complete / "results.csv", work, args.fly_every_offset
    )
    problems += more
    for line in problems:
        print(line, file=sys.stderr)
    print(
        f"{kills} kills and {cuts} cut offsets over {len(reference)} episodes: "
        f"{len(problems)} problems"
    )
    if args.work is None:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
