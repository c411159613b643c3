"""Regenerate the synthetic shape models in this folder, byte for byte.

    python scenarios/shapes/make_bodies.py            # rewrite them
    python scenarios/shapes/make_bodies.py --check    # exit 1 if a file differs
    python scenarios/shapes/make_bodies.py --seed 7 --out out/bodies7   # unseen bodies

The published model beside them (25143itokawa.obj) is not made here; README.md names its
source. Another --seed gives bodies of the same kinds that no scenario here was built on.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from cffdi.world.bodies import generate_contact_binary, generate_pitted_body, obj_text
from cffdi.world.shape import ShapeModel

HERE = Path(__file__).resolve().parent

#: File name -> (description, generator); each is called with the seed and the sizes below.
BODIES: dict[str, tuple[str, Callable[..., ShapeModel]]] = {
    "contact_binary.obj": (
        "contact binary: two unequal lobes joined by a narrow neck",
        generate_contact_binary,
    ),
    "pitted.obj": ("rounded body with six deep, steep-walled pits", generate_pitted_body),
}
SUBDIVISIONS = 5
LONG_AXIS_M = 450.0


def body_bytes(name: str, seed: int = 0) -> bytes:
    """The exact content of the shipped file ``name`` (seed 0), or of its kind at another seed,
    made afresh."""
    description, make = BODIES[name]
    shape = make(seed=seed, subdivisions=SUBDIVISIONS, long_axis_m=LONG_AXIS_M)
    call = f"{make.__name__}(seed={seed}, subdivisions={SUBDIVISIONS}, long_axis_m={LONG_AXIS_M})"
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
    parser.add_argument("--seed", type=int, default=0, help="generator seed (0: the shipped files)")
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    if not args.check:
        args.out.mkdir(parents=True, exist_ok=True)
    differs = 0
    for name in BODIES:
        fresh = body_bytes(name, args.seed)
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
