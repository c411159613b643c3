"""``python -m cffdi.scenario``: print or write the generated scenario reference.

``--write docs/scenario.md`` regenerates the committed reference; ``--toml`` switches to the
default scenario file, so ``--toml --write scenarios/default.toml`` regenerates that.
``--check FILE`` exits 1 when FILE is out of date, for CI.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cffdi.scenario.docs import schema_markdown, to_toml


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    parser = argparse.ArgumentParser(prog="python -m cffdi.scenario", description=__doc__)
    parser.add_argument("--toml", action="store_true", help="the default TOML, not markdown")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--write", metavar="FILE", help="write the text to FILE")
    group.add_argument("--check", metavar="FILE", help="exit 1 if FILE differs from the text")
    args = parser.parse_args(argv)
    text = to_toml() if args.toml else schema_markdown()
    if args.write:
        Path(args.write).write_text(text, encoding="utf-8")
    elif args.check:
        path = Path(args.check)
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            what = "--toml " if args.toml else ""
            print(
                f"{path} is out of date: run python -m cffdi.scenario {what}--write {path}",
                file=sys.stderr,
            )
            return 1
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
