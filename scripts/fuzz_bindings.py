"""Long fuzz run over the bound entry points of cffdi._core (tests/python/bindings_fuzz.py).

    .venv/bin/python scripts/fuzz_bindings.py --calls 100000 --seed 0

Calls run in worker subprocesses, in batches, so that a crash (a signal, an abort) is counted
and the run goes on after it; each call is under a hang watchdog (faulthandler ends the worker
after --timeout s and the call counts as a hang). Call i of a run is drawn from a generator
seeded with (seed, i) alone, so `--replay SEED:I` prints and runs exactly that call again.
Prints the counts of calls, crashes, hangs and raw tracebacks (an exception other than a
clean ValueError/TypeError/IndexError/AttributeError/KeyError with a message), with each
one's reproducer; exits 1 if there is any.
"""

from __future__ import annotations

import argparse
import faulthandler
import os
import random
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))

import bindings_fuzz


class RandomSource:
    def __init__(self, seed: int, index: int) -> None:
        self.rng = random.Random(f"{seed}:{index}")

    def choice(self, options: Any) -> Any:
        return options[self.rng.randrange(len(options))]

    def integer(self, low: int, high: int) -> int:
        return self.rng.randint(low, high)

    def real(self) -> float:
        return self.choice((*bindings_fuzz._EXTREME_FLOATS, self.rng.gauss(0.0, 1000.0)))


def draw(seed: int, index: int) -> bindings_fuzz.Call:
    src = RandomSource(seed, index)
    entry = src.choice(bindings_fuzz.entry_points())
    return bindings_fuzz.make_call(src, entry)


def worker(seed: int, start: int, stop: int, timeout: float) -> None:
    """Runs calls start..stop-1, one line per call on stdout: 'S i' before, 'R i msg' if raw."""
    faulthandler.enable()
    out = sys.stdout
    for i in range(start, stop):
        out.write(f"S {i}\n")
        out.flush()
        call = draw(seed, i)
        faulthandler.dump_traceback_later(timeout, exit=True)
        raw = bindings_fuzz.problem(call)
        faulthandler.cancel_dump_traceback_later()
        if raw is not None:
            out.write(f"R {i} {raw.splitlines()[0][:300]}\n")
    out.write("D\n")
    out.flush()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batch", type=int, default=5000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=10.0)
    parser.add_argument("--replay", help="SEED:I: print call I of seed SEED and run it here")
    parser.add_argument("--worker", nargs=3, type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(*args.worker, timeout=args.timeout)
        return 0
    if args.replay:
        seed, index = (int(v) for v in args.replay.split(":"))
        call = draw(seed, index)
        print(call, flush=True)
        print(bindings_fuzz.problem(call) or "clean")
        return 0

    started = time.monotonic()
    pending = [(s, min(s + args.batch, args.calls)) for s in range(0, args.calls, args.batch)]
    running: list[tuple[subprocess.Popen[str], int, int]] = []
    crashes: list[str] = []
    hangs: list[str] = []
    raw: list[str] = []
    done = 0
    me = [sys.executable, os.path.abspath(__file__), "--timeout", str(args.timeout)]
    while pending or running:
        while pending and len(running) < args.jobs:
            start, stop = pending.pop(0)
            proc = subprocess.Popen(
                [*me, "--worker", str(args.seed), str(start), str(stop)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
            running.append((proc, start, stop))
        proc, start, stop = running.pop(0)
        out, err = proc.communicate()
        last = start - 1
        finished = False
        for line in out.splitlines():
            kind, _, rest = line.partition(" ")
            if kind == "S":
                last = int(rest)
            elif kind == "R":
                index, _, message = rest.partition(" ")
                raw.append(f"{message}  (replay: --replay {args.seed}:{index})")
            elif kind == "D":
                finished = True
        done += last - start + 1
        if not finished:
            try:
                shown = repr(draw(args.seed, last))
            except Exception as exc:
                shown = f"(drawing the call failed: {exc!r})"
            what = f"call {last}: {shown} (replay: --replay {args.seed}:{last})"
            tail = " | ".join(err.strip().splitlines()[:3])
            (hangs if "Timeout (" in err else crashes).append(f"{what}\n      {tail}")
            if last + 1 < stop:
                pending.insert(0, (last + 1, stop))
        print(f"{done}/{args.calls} calls, {len(crashes)} crashes, {len(hangs)} hangs,"
              f" {len(raw)} raw tracebacks", flush=True)  # fmt: skip

    elapsed = time.monotonic() - started
    print(f"\ncalls {done}, crashes {len(crashes)}, hangs > {args.timeout:g} s {len(hangs)},"
          f" raw tracebacks {len(raw)}  ({elapsed:.0f} s, seed {args.seed},"
          f" {len(bindings_fuzz.entry_points())} entry points)")  # fmt: skip
    for title, items in (("crashes", crashes), ("hangs", hangs), ("raw tracebacks", raw)):
        for item in items:
            print(f"  {title}: {item}")
    return 1 if crashes or hangs or raw else 0


if __name__ == "__main__":
    sys.exit(main())
