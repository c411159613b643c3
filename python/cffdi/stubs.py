"""Generate the type stubs of the compiled module, or check that the committed ones are current.

``python -m cffdi.stubs`` writes ``python/cffdi/_core.pyi`` with pybind11-stubgen;
``python -m cffdi.stubs --check`` exits 1 when the committed stubs differ from the module.
"""

from __future__ import annotations

import argparse
import difflib
import subprocess
import sys
import tempfile
from pathlib import Path

STUB_PATH = Path(__file__).with_name("_core.pyi")


def generate() -> str:
    """Return the stub text that pybind11-stubgen produces for ``cffdi._core``."""
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [
                sys.executable,
                "-m",
                "pybind11_stubgen",
                "cffdi._core",
                "--output-dir",
                tmp,
                "--numpy-array-use-type-var",
                "--exit-code",
            ],
            check=True,
            capture_output=True,
            text=True,
        )
        return (Path(tmp) / "cffdi" / "_core.pyi").read_text()


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(prog="python -m cffdi.stubs", description=__doc__)
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args(argv)
    text = generate()
    if not args.check:
        STUB_PATH.write_text(text)
        print(f"wrote {STUB_PATH}")
        return 0
    current = STUB_PATH.read_text() if STUB_PATH.exists() else ""
    if current == text:
        print(f"{STUB_PATH.name} is current")
        return 0
    diff = difflib.unified_diff(
        current.splitlines(), text.splitlines(), "committed", "generated", lineterm=""
    )
    print("\n".join(diff))
    print(f"{STUB_PATH} is out of date: run `python -m cffdi.stubs`", file=sys.stderr)
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
