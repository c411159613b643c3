"""Campaigns: closed-loop episodes over scenarios x methods x seeds, run in parallel into one
results table, ``results.csv``, with a summary table and plot per scenario and method and the
confusion matrices per severity and method (cffdi.confusion).

An episode is identified by its key (scenario name, method, seed). Its row is appended to
``results.csv`` the moment it finishes, so a killed campaign keeps every finished episode and a
rerun with the same output directory runs only the episodes missing from the file. Once every
episode has finished, the file is rewritten in plan order (scenarios, methods, seeds as given),
whatever order the workers finished in. The local
pool's workers ignore Ctrl-C (the campaign stops them) and exit when the campaign's process
dies, so that a killed campaign leaves no process behind.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from cffdi.campaign_results import (
    COLUMNS,
    EpisodeKey,
    Row,
    TableRow,
    appender,
    cell,
    read_results,
    row_key,
    summarise,
    write_results,
    write_table,
)
from cffdi.episode import METHODS, run_episode
from cffdi.errors import CffdiError
from cffdi.interrupts import sigint_deferred
from cffdi.scenario import Scenario, load_scenario, with_named_overrides
from cffdi.simulation import Simulation, build_simulation

# The paper reports the severe faults isolated within 0.4 s of their onset; a campaign counts
# the episodes that meet that mark.
ISOLATION_DEADLINE_S = 0.4
# FDI steps fall on frame times built from sums of time steps; this keeps them on their frame.
TIME_TOLERANCE_S = 1e-9
# Campaigns compare FDI methods: "none" declares nothing, so it has nothing to count.
CAMPAIGN_METHODS = tuple(m for m in METHODS if m != "none")


@dataclass(frozen=True)
class Episode:
    """One episode to fly: the validated scenario, the FDI method and the seed.

    The scenario travels whole, so a remote worker needs no copy of its file (only of a shape
    file it names, at the same path).
    """

    scenario: Scenario
    method: str
    seed: int

    @property
    def key(self) -> EpisodeKey:
        return (self.scenario.name, self.method, self.seed)


@dataclass(frozen=True)
class CampaignResult:
    rows: list[Row]  # the campaign's episodes in plan order, as results.csv holds them
    ran: list[EpisodeKey]  # the episodes this call flew; the others were already finished
    table: list[TableRow]
    files: list[Path]


def run_campaign(
    scenarios: Sequence[Path],
    methods: Sequence[str],
    seeds: Sequence[int],
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> CampaignResult:
    """Fly every episode of scenarios x methods x seeds not yet in ``out/results.csv``.

    `overrides` (dotted keys, as :func:`cffdi.scenario.with_overrides` takes them) apply to every
    scenario, and name it: ``fault_free[fdi.tau=1e4]``, so that a results.csv never mixes
    flights of one file under different settings.

    Runs on a local process pool of `workers` (default: one per CPU) or, with `scheduler`
    (an address such as ``tcp://host:8786``), on that Dask cluster. Writes ``results.csv``,
    ``table.csv`` and ``campaign.png`` into `out`. `progress=None` shows a bar on a terminal.
    """
    if workers is not None and workers < 1:
        raise CffdiError(f"workers must be at least 1, got {workers}")
    if workers is not None and scheduler is not None:
        raise CffdiError("give workers (a local pool) or scheduler (a Dask cluster), not both")
    episodes = plan_episodes(scenarios, methods, seeds, overrides)
    out.mkdir(parents=True, exist_ok=True)
    results_path = out / "results.csv"
    finished = {row_key(row, results_path) for row in read_results(results_path)}
    pending = [episode for episode in episodes if episode.key not in finished]
    with appender(results_path) as append:
        failures = _fly(pending, append, workers, scheduler, progress)
    if failures:
        lines = "\n".join(f"  {key}: {type(exc).__name__}: {exc}" for key, exc in failures)
        raise CffdiError(
            f"{len(failures)} of {len(pending)} episodes failed (the finished ones are kept in "
            f"{results_path}; a rerun retries only the failed ones):\n{lines}"
        )
    by_key: dict[EpisodeKey, Row] = {}
    for row in read_results(results_path):
        by_key.setdefault(row_key(row, results_path), row)
    rows = [by_key[episode.key] for episode in episodes]
    write_results(results_path, rows)
    names = list(dict.fromkeys(episode.scenario.name for episode in episodes))
    table = summarise(rows, names, list(dict.fromkeys(methods)))
    from cffdi.confusion import write_confusion

    files = [
        results_path,
        write_table(table, out / "table.csv"),
        _plot(table, out),
        *write_confusion(rows, out),
    ]
    return CampaignResult(rows, [e.key for e in pending], table, files)


def plan_episodes(
    scenarios: Sequence[Path],
    methods: Sequence[str],
    seeds: Sequence[int],
    overrides: Mapping[str, Any] | None = None,
) -> list[Episode]:
    """Every episode, scenario by scenario so that a worker mostly reuses its built scenario."""
    if not scenarios:
        raise CffdiError("no scenario files given")
    if not methods:
        raise CffdiError(f"no methods given; campaigns compare {', '.join(CAMPAIGN_METHODS)}")
    for method in methods:
        if method not in CAMPAIGN_METHODS:
            raise CffdiError(
                f"unknown campaign method {method!r}; campaigns compare the FDI methods "
                f"{', '.join(CAMPAIGN_METHODS)}"
            )
    if len(seeds) == 0:
        raise CffdiError("seeds is empty; give at least one seed")
    for seed in seeds:
        if int(seed) != seed or seed < 0:
            raise CffdiError(f"seeds must be integers >= 0, got {seed!r}")
    loaded: dict[str, Path] = {}
    episodes = []
    for path in dict.fromkeys(Path(p) for p in scenarios):
        scenario = with_named_overrides(load_scenario(path), overrides or {})
        if scenario.name in loaded:
            raise CffdiError(
                f"scenario name {scenario.name!r} is in both {loaded[scenario.name]} and {path}; "
                "episodes are keyed by name, so each file needs its own"
            )
        loaded[scenario.name] = path
        for method in dict.fromkeys(methods):
            episodes.extend(Episode(scenario, method, int(s)) for s in dict.fromkeys(seeds))
    return episodes


def run_one(episode: Episode) -> Row:
    """Fly one episode (in a worker) and return its results.csv row."""
    sim = _simulation(episode.scenario)
    result = run_episode(sim, method=episode.method, seed=episode.seed, progress=False)
    return episode_row(result.summary)


@functools.cache
def _simulation(scenario: Scenario) -> Simulation:
    # Building the body and its landmark map costs more than a geometric episode: once per
    # scenario and process.
    return build_simulation(scenario)


def episode_row(summary: Mapping[str, Any]) -> Row:
    """The results.csv row of an FDI episode's summary; empty cells for None."""
    onset, detected = summary["fault_onset_s"], summary["detected_at_s"]
    isolated = summary["isolated_at_s"]
    if onset is None:
        within, false_alarm = detected is None, detected is not None
    else:
        within = (
            summary["isolated_fault"] == summary["true_fault"]
            and isolated is not None
            and isolated - onset <= ISOLATION_DEADLINE_S + TIME_TOLERANCE_S
            and detected is not None
            and detected >= onset - TIME_TOLERANCE_S
        )
        false_alarm = detected is not None and detected < onset - TIME_TOLERANCE_S
    values = {
        **{key: summary[key] for key in COLUMNS if key in summary},
        "within_0_4_s": within,
        "false_alarm": false_alarm,
        "fdi_ms": summary["step_time_ms"]["fdi"],
        "planning_ms": summary["step_time_ms"]["planning"],
    }
    return {column: cell(values[column]) for column in COLUMNS}


def _plot(table: Sequence[TableRow], out: Path) -> Path:
    from cffdi.plots import plot_campaign

    fractions: dict[str, dict[str, float]] = {}
    for t in table:
        fractions.setdefault(t.scenario, {})[t.method] = t.within_0_4_s
    return plot_campaign(fractions, out / "campaign.png", deadline_s=ISOLATION_DEADLINE_S)


Outcome = tuple[Episode, Row | BaseException]


def _fly(
    pending: Sequence[Episode],
    append: Callable[[Row], None],
    workers: int | None,
    scheduler: str | None,
    progress: bool | None,
) -> list[tuple[EpisodeKey, BaseException]]:
    """Run the episodes, appending each row as it arrives; returns the failed episodes."""
    if not pending:
        return []
    failures = []
    outcomes = _dask(pending, scheduler) if scheduler else _local(pending, workers)
    disable = None if progress is None else not progress
    with (
        contextlib.closing(outcomes),
        tqdm(total=len(pending), desc="campaign", unit="episode", disable=disable) as bar,
    ):
        for episode, outcome in outcomes:
            if isinstance(outcome, BaseException):
                failures.append((episode.key, outcome))
            else:
                append(outcome)
            bar.update()
    return failures


def _local(pending: Sequence[Episode], workers: int | None) -> Iterator[Outcome]:
    # spawn, not fork: a forked child would inherit the parent's threads (tqdm's monitor, a Dask
    # client) in whatever state they are; a fresh interpreter costs about a second per worker.
    pool = ProcessPoolExecutor(
        max_workers=min(workers or os.cpu_count() or 1, len(pending)),
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_start,
        initargs=(os.getpid(),),
    )
    finished = False
    try:
        # The workers start during the submissions: with Ctrl-C blocked, they inherit it blocked
        # until they ignore it, so that one arriving while they import is not theirs to report.
        with sigint_deferred():
            futures = {pool.submit(run_one, episode): episode for episode in pending}
        for future in as_completed(futures):
            yield futures[future], _outcome(future)
        finished = True
    finally:
        if not finished:
            # Interrupted (Ctrl-C, an error, the caller closing us): the running episodes are
            # lost anyway, so the workers go now rather than after their episode.
            _terminate_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)


_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_PARENT_POLL_S = 0.5


def _worker_start(parent: int) -> None:
    """In each worker: Ctrl-C is the campaign's to handle, and the worker dies with it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    # tqdm's default lock is a named semaphore of the spawned worker; a worker stopped mid-episode
    # would leave it to the resource tracker, which then warns. A worker draws no bars.
    tqdm.set_lock(threading.RLock())
    if sys.platform.startswith("linux"):
        # The kernel kills the worker the moment the campaign's process dies, even mid-episode.
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    else:
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    if os.getppid() != parent:  # the campaign died before the watch began
        os._exit(1)


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        threading.Event().wait(_PARENT_POLL_S)
    os._exit(1)


def _terminate_workers(pool: ProcessPoolExecutor) -> None:
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


def _dask(pending: Sequence[Episode], address: str) -> Iterator[Outcome]:
    try:
        import distributed
    except ImportError:
        raise CffdiError(
            "a Dask scheduler needs dask and distributed: pip install 'cffdi[campaign]'"
        ) from None
    try:
        # Checked first: a Client that fails on a malformed address hangs for a minute in
        # its finaliser.
        distributed.comm.resolve_address(address)
        client = distributed.Client(address, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise CffdiError(f"cannot connect to the Dask scheduler at {address}: {exc}") from exc
    with client:
        # pure=False: every episode is its own task, never merged with an equal-looking one.
        futures = [client.submit(run_one, episode, pure=False) for episode in pending]
        episodes = {future.key: episode for future, episode in zip(futures, pending, strict=True)}
        for future in distributed.as_completed(futures, loop=client.loop):
            yield episodes[future.key], _outcome(future)


def _outcome(future: Any) -> Row | BaseException:
    try:
        return future.result()
    except Exception as exc:  # a failed episode is reported at the end, not a lost campaign
        return exc
