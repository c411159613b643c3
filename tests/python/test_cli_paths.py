"""The command line's outputs and streams: every bad --out, an unwritable file, a closed stdout
and an unreadable shape model end in one line on stderr and a non-zero status, never a
traceback, and nothing is written where it was not asked for."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from cffdi.cli import main

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "case3_visually_deprived_severe.toml"


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("command", ["run", "campaign", "calibrate"])
def test_an_empty_out_is_refused_and_nothing_lands_in_the_working_directory(
    command, tmp_path, monkeypatch, capsys
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main([command, str(SCENARIO), "--out", ""]) == 2
    assert _one_line(capsys) == f"cffdi {command}: --out must not be empty"
    assert list(tmp_path.iterdir()) == []


def test_an_out_that_cannot_be_a_directory_is_named_before_any_work(tmp_path, capsys) -> None:
    afile = tmp_path / "afile"
    afile.write_text("")
    assert main(["run", str(SCENARIO), "--out", str(afile)]) == 2
    assert _one_line(capsys) == f"cffdi run: --out {afile} exists and is not a directory"
    assert main(["campaign", str(SCENARIO), "--out", str(afile / "x")]) == 2
    assert _one_line(capsys).startswith(f"cffdi campaign: --out {afile / 'x'} cannot be created")
    if Path("/proc/self").is_dir():
        assert main(["run", str(SCENARIO), "--out", "/proc/cffdi-out"]) == 2
        assert "--out /proc/cffdi-out cannot be created" in _one_line(capsys)


def test_distributions_names_the_png_it_writes(tmp_path, capsys) -> None:
    folder = tmp_path / "figures"
    folder.mkdir()
    assert main(["distributions", str(SCENARIO), "--out", str(folder), "--samples", "5"]) == 2
    assert _one_line(capsys) == f"cffdi distributions: --out must name a .png file, got {folder}"
    png = tmp_path / "new" / "fig3.png"  # its folder is created
    assert main(["distributions", str(SCENARIO), "--out", str(png), "--samples", "5"]) == 0
    assert f"wrote {png}\n" in capsys.readouterr().out
    assert png.stat().st_size > 0 and sorted(p.name for p in png.parent.iterdir()) == ["fig3.png"]


def test_a_file_that_cannot_be_written_is_one_line(tmp_path, monkeypatch, capsys) -> None:
    import cffdi.outputs

    def full_disk(result, out):
        raise OSError(28, "No space left on device", str(out / "summary.json"))

    monkeypatch.setattr(cffdi.outputs, "write_outputs", full_disk)
    out = tmp_path / "run"
    assert main(["run", str(SCENARIO), "--out", str(out), "--no-plots"]) == 1
    assert _one_line(capsys) == f"cffdi run: {out / 'summary.json'}: No space left on device"


def test_a_closed_stdout_is_one_line_and_a_failure(tmp_path) -> None:
    # The reader is gone before cffdi writes: `cffdi validate ... | head -c0`.
    with subprocess.Popen(
        [sys.executable, "-m", "cffdi.cli", "validate", str(SCENARIO)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=60) == 1
    assert err == "cffdi validate: standard output was closed\n"


@pytest.mark.parametrize(
    ("name", "content", "scale", "expected"),
    [
        ("garbage.obj", bytes(range(256)) * 4, 1.0, "not a text OBJ file"),
        ("garbage.ply", b"ply\nformat ascii 1.0\nend_header\n\xff", 1.0, "not a readable PLY"),
        ("sphere.obj", None, 1e-200, "at scale 1e-200 its vertices reach"),
    ],
)
def test_an_unusable_shape_file_is_one_line(
    tmp_path, capsys, name, content, scale, expected
) -> None:
    shape = tmp_path / name
    if content is None:
        trimesh.creation.icosphere(subdivisions=2, radius=200.0).export(shape)
    else:
        shape.write_bytes(content)
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'[world]\nshape = "{name}"\nshape_scale = {scale}\n')
    assert main(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-plots"]) == 1
    line = _one_line(capsys)
    assert line.startswith(f"cffdi run: {shape}: ") and expected in line
