"""Regenerate the synthetic shape models in this folder, byte for byte.

    python scenarios/shapes/make_bodies.py            # rewrite them
    python scenarios/shapes/make_bodies.py --check    # exit 1 if a file differs

The published model beside them (25143itokawa.obj) is not made here; README.md names its
source.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from cffdi.world.bodies import generate_contact_binary, generate_pitted_body, obj_text
from cffdi.world.shape import ShapeModel

HERE = Path(__file__).resolve().parent

#: File name -> (description, the call as the header quotes it, the call itself).
BODIES: dict[str, tuple[str, str, Callable[[], ShapeModel]]] = {
    "contact_binary.obj": (
        "contact binary: two unequal lobes joined by a narrow neck",
        "generate_contact_binary(seed=0, subdivisions=5, long_axis_m=450.0)",
        lambda: generate_contact_binary(seed=0, subdivisions=5, long_axis_m=450.0),
    ),
    "pitted.obj": (
        "rounded body with six deep, steep-walled pits",
        "generate_pitted_body(seed=0, subdivisions=5, long_axis_m=450.0)",
        lambda: generate_pitted_body(seed=0, subdivisions=5, long_axis_m=450.0),
    ),
}


def body_bytes(name: str) -> bytes:
    """The exact content of the shipped file ``name``, made afresh."""
    description, call, make = BODIES[name]
    shape = make()
    header = [
        f"cffdi synthetic shape model: {description}",
        f"made by scenarios/shapes/make_bodies.py with cffdi.world.bodies.{call}",
        "units: metres; origin: centre of mass; axes: principal axes, long axis = x",
        f"{len(shape.mesh.vertices)} vertices, {len(shape.mesh.faces)} faces",
    ]
    return obj_text(shape, header).encode("ascii")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    parser.add_argument("--out", type=Path, default=HERE, help="folder of the files")
    args = parser.parse_args(argv)
    differs = 0
    for name in BODIES:
        fresh = body_bytes(name)
        target = args.out / name
        if args.check:
            same = target.is_file() and target.read_bytes() == fresh
            differs += not same
            print(f"{target}: {'identical' if same else 'differs'}")
        else:
            target.write_bytes(fresh)
            print(f"{target}: {len(fresh)} bytes")
    return 1 if differs else 0


if __name__ == "__main__":
    sys.exit(main())
