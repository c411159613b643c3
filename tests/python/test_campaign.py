"""Campaigns: rows and table agree with the episodes' summaries, a rerun runs only what is
missing, and the local pool (any worker count) and a Dask cluster give the same rows."""

from __future__ import annotations

import csv
import logging
import re
import statistics
import sys
from pathlib import Path

import pytest

from cffdi import campaign as campaign_module
from cffdi.campaign import run_campaign
from cffdi.campaign_results import COLUMNS, TIMING_COLUMNS, Row, read_results
from cffdi.cli import main
from cffdi.episode import run_episode
from cffdi.errors import CffdiError
from cffdi.scenario import load_scenario
from cffdi.simulation import build_simulation

SEVERE = "case3_visually_deprived_severe"
FAULT_FREE = "fault_free"
METHODS = ["passive", "threshold"]
SEEDS = [0, 1]


@pytest.fixture(scope="module")
def scenario_files(repo_root) -> list[Path]:
    return [repo_root / "scenarios" / f"{name}.toml" for name in (SEVERE, FAULT_FREE)]


@pytest.fixture(scope="module")
def two_worker_campaign(scenario_files, tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    return run_campaign(scenario_files, METHODS, SEEDS, out, workers=2, progress=False), out


def _without_timing(rows: list[Row]) -> list[tuple[str, ...]]:
    """Rows in key order without the wall-clock cells, which differ from run to run."""
    kept = [c for c in COLUMNS if c not in TIMING_COLUMNS]
    return sorted(tuple(row[c] for c in kept) for row in rows)


def _cell(value) -> str:
    return "" if value is None else repr(value) if isinstance(value, float) else str(value)


def test_rows_and_table_say_what_the_summaries_say(scenario_files, two_worker_campaign) -> None:
    result, out = two_worker_campaign
    assert len(read_results(out / "results.csv")) == 8
    rows = {(r["scenario"], r["method"], int(r["seed"])): r for r in result.rows}
    assert len(rows) == 8
    for path in scenario_files:
        sim = build_simulation(load_scenario(path))
        for method in METHODS:
            for seed in SEEDS:
                s = run_episode(sim, method=method, seed=seed, progress=False).summary
                row = rows[(s["scenario"], method, seed)]
                for key in ("true_fault", "severity", "fault_onset_s", "detected_at_s"):
                    assert row[key] == _cell(s[key]), key
                for key in ("isolated_at_s", "isolated_fault", "mean_ei"):
                    assert row[key] == _cell(s[key]), key
                assert float(row["position_error_rms_m"]) == s["position_error_rms_m"]
                if s["fault_onset_s"] is None:
                    expected = s["detected_at_s"] is None
                else:
                    expected = (
                        s["isolated_fault"] == s["true_fault"]
                        and s["isolated_at_s"] - s["fault_onset_s"] <= 0.4 + 1e-9
                        and s["detected_at_s"] >= s["fault_onset_s"] - 1e-9
                    )
                assert row["within_0_4_s"] == str(expected)
    # The paper's result, which these scenarios reproduce: every episode within 0.4 s.
    assert {r["within_0_4_s"] for r in result.rows} == {"True"}
    assert {r["false_alarm"] for r in result.rows} == {"False"}

    table = {(t.scenario, t.method): t for t in result.table}
    assert list(table) == [(n, m) for n in (SEVERE, FAULT_FREE) for m in METHODS]
    for (name, method), t in table.items():
        group = [r for r in result.rows if r["scenario"] == name and r["method"] == method]
        assert t.episodes == len(group) == len(SEEDS)
        assert t.within_0_4_s == sum(r["within_0_4_s"] == "True" for r in group) / len(group)
        assert t.false_alarms == 0
    delays = [
        float(r["isolated_at_s"]) - float(r["fault_onset_s"])
        for r in result.rows
        if r["scenario"] == SEVERE and r["method"] == "passive"
    ]
    assert table[(SEVERE, "passive")].median_isolation_delay_s == statistics.median(delays)
    assert table[(FAULT_FREE, "passive")].median_isolation_delay_s is None
    with (out / "table.csv").open(newline="") as f:
        written = list(csv.DictReader(f))
    assert [(r["scenario"], r["method"], float(r["within_0_4_s"])) for r in written] == [
        (t.scenario, t.method, t.within_0_4_s) for t in result.table
    ]
    assert (out / "campaign.png").stat().st_size > 0


def test_one_worker_gives_the_rows_of_two(scenario_files, two_worker_campaign, tmp_path) -> None:
    two, out = two_worker_campaign
    one = run_campaign(scenario_files, METHODS, SEEDS, tmp_path, workers=1, progress=False)
    assert _without_timing(one.rows) == _without_timing(two.rows)
    # Both files hold the episodes in plan order, however the two workers finished.
    assert _without_timing(read_results(out / "results.csv")) == _without_timing(two.rows)


def test_a_rerun_runs_only_the_missing_episodes(scenario_files, tmp_path, monkeypatch) -> None:
    severe = scenario_files[:1]
    first = run_campaign(severe, ["threshold"], [0, 1], tmp_path, workers=1, progress=False)
    assert first.ran == [(SEVERE, "threshold", 0), (SEVERE, "threshold", 1)]
    second = run_campaign(severe, ["threshold"], [0, 1, 2], tmp_path, workers=1, progress=False)
    assert second.ran == [(SEVERE, "threshold", 2)]
    # The first two rows are the very rows written first, wall-clock cells included.
    assert second.rows[:2] == first.rows
    assert len(read_results(tmp_path / "results.csv")) == 3

    def no_pool(*args, **kwargs):
        raise AssertionError("a finished campaign must not start workers")

    monkeypatch.setattr(campaign_module, "ProcessPoolExecutor", no_pool)
    third = run_campaign(severe, ["threshold"], [2, 1, 0], tmp_path, progress=False)
    assert third.ran == []
    assert sorted(third.rows, key=lambda r: r["seed"]) == second.rows
    # The file follows the last plan, whatever order the rows were written in.
    assert [r["seed"] for r in read_results(tmp_path / "results.csv")] == ["2", "1", "0"]


def test_a_row_cut_short_by_a_kill_is_dropped(scenario_files, two_worker_campaign) -> None:
    _, out = two_worker_campaign
    results = out / "results.csv"
    finished = results.read_text()
    with results.open("a") as f:
        f.write(f"{SEVERE},threshold,5,geome")
    assert len(read_results(results)) == 8
    again = run_campaign(scenario_files, METHODS, SEEDS, out, progress=False)
    assert again.ran == []
    assert results.read_text() == finished


def test_a_dask_cluster_gives_the_rows_of_the_local_pool(
    scenario_files, two_worker_campaign, tmp_path, caplog
) -> None:
    distributed = pytest.importorskip("distributed")
    # The cluster logs every start and stop at INFO, which would bury the live test log.
    caplog.set_level(logging.WARNING, logger="distributed")
    two, _ = two_worker_campaign
    with distributed.LocalCluster(
        processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        result = run_campaign(
            scenario_files,
            METHODS,
            SEEDS,
            tmp_path,
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    assert len(result.ran) == 8
    assert _without_timing(result.rows) == _without_timing(two.rows)


def test_a_failed_episode_is_named_and_the_finished_ones_are_kept(scenario_files, tmp_path) -> None:
    too_short = tmp_path / "too_short.toml"  # ends before its first FDI step
    too_short.write_text('name = "too_short"\n[simulation]\nduration_s = 0.5\n')
    files = [scenario_files[0], too_short]
    # The second attempt flies only the failed episode: the other one is in results.csv.
    for pending in (2, 1):
        with pytest.raises(
            CffdiError,
            match=rf"(?s)1 of {pending} episodes failed.*'too_short', 'threshold', 0\): Cffdi",
        ):
            run_campaign(files, ["threshold"], [0], tmp_path, workers=1, progress=False)
        rows = read_results(tmp_path / "results.csv")
        assert [(r["scenario"], r["seed"]) for r in rows] == [(SEVERE, "0")]


def test_a_bad_scheduler_address_is_named(scenario_files, tmp_path) -> None:
    pytest.importorskip("distributed")
    with pytest.raises(CffdiError, match="Dask scheduler at nonsense: missing port"):
        run_campaign(scenario_files, METHODS, SEEDS, tmp_path, scheduler="nonsense")


def test_bad_inputs_name_the_problem(scenario_files, tmp_path, monkeypatch) -> None:
    with pytest.raises(CffdiError, match=r"'none'.*passive, threshold"):
        run_campaign(scenario_files, ["none"], SEEDS, tmp_path)
    with pytest.raises(CffdiError, match="'bogus'"):
        run_campaign(scenario_files, ["passive", "bogus"], SEEDS, tmp_path)
    missing = tmp_path / "missing.toml"
    with pytest.raises(CffdiError, match=re.escape(f"{missing}: no such scenario file")):
        run_campaign([missing], METHODS, SEEDS, tmp_path)
    with pytest.raises(CffdiError, match="seeds is empty"):
        run_campaign(scenario_files, METHODS, [], tmp_path)
    with pytest.raises(CffdiError, match="seeds must be integers >= 0, got -1"):
        run_campaign(scenario_files, METHODS, [-1], tmp_path)
    with pytest.raises(CffdiError, match="workers must be at least 1"):
        run_campaign(scenario_files, METHODS, SEEDS, tmp_path, workers=0)
    twin = tmp_path / "twin.toml"
    twin.write_text(f'name = "{SEVERE}"\n')
    with pytest.raises(CffdiError, match=f"'{SEVERE}' is in both .* and {re.escape(str(twin))}"):
        run_campaign([scenario_files[0], twin], METHODS, SEEDS, tmp_path)

    other = tmp_path / "other"
    other.mkdir()
    foreign = "a,b\n1,2\n"
    (other / "results.csv").write_text(foreign)
    with pytest.raises(CffdiError, match=r"results\.csv has the columns \['a', 'b'\]"):
        run_campaign(scenario_files, METHODS, SEEDS, other)
    assert (other / "results.csv").read_text() == foreign

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if Dask were not installed
    with pytest.raises(CffdiError, match=r"cffdi\[campaign\]"):
        run_campaign(scenario_files, METHODS, SEEDS, tmp_path / "dask", scheduler="tcp://x:1")


def test_the_command_line_writes_the_files(scenario_files, tmp_path, capsys) -> None:
    out = tmp_path / "cli"
    argv = ["campaign", *map(str, scenario_files), "--methods", "threshold", "--seeds", "1"]
    assert main([*argv, "--seed-start", "3", "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "2 episodes: 2 run now, 0 already in" in printed
    assert f"{SEVERE}  threshold" in printed
    for name in ("results.csv", "table.csv", "campaign.png"):
        assert f"wrote {out / name}" in printed
        assert (out / name).is_file()
    assert [r["seed"] for r in read_results(out / "results.csv")] == ["3", "3"]

    assert main([*argv, "--out", str(out), "--methods", "none"]) == 2
    assert "'none' is not one of passive, threshold" in capsys.readouterr().err
    assert main([*argv, "--out", str(out), "--seeds", "0"]) == 2
    assert main(["campaign", str(tmp_path / "missing.toml"), "--out", str(out)]) == 1
    assert "no such scenario file" in capsys.readouterr().err


def test_overrides_apply_to_every_scenario_and_name_it(scenario_files, tmp_path, capsys) -> None:
    argv = ["campaign", *map(str, scenario_files), "--methods", "threshold", "--seeds", "1"]
    out = str(tmp_path / "set")
    assert main([*argv, "--out", out, "--no-progress", "--set", "fault.onset_s=2.5"]) == 0
    rows = read_results(Path(out) / "results.csv")
    assert [r["scenario"] for r in rows] == [
        f"{SEVERE}[fault.onset_s=2.5]",
        f"{FAULT_FREE}[fault.onset_s=2.5]",
    ]
    assert rows[0]["fault_onset_s"] == "2.5"
    # Repeated --set flags add up, as several values after one do.
    twice = str(tmp_path / "twice")
    flags = ["--set", "fault.onset_s=2.5", "--set", "fdi.tau=1e4"]
    assert main([*argv, "--out", twice, "--no-progress", *flags]) == 0
    assert read_results(Path(twice) / "results.csv")[0]["scenario"] == (
        f"{SEVERE}[fault.onset_s=2.5,fdi.tau=10000.0]"
    )
    capsys.readouterr()
    assert main([*argv, "--out", out, "--set", "fdi.tau"]) == 2
    assert "an override is KEY=VALUE" in capsys.readouterr().err
    assert main([*argv, "--out", out, "--set", "fdi.taux=3"]) == 1
    assert "did you mean 'fdi.tau'" in capsys.readouterr().err
