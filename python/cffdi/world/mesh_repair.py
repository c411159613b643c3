"""Reading a published shape model and repairing what publishing does to a mesh.

Shape models from the PDS, SPICE DSK exports and mesh tools are closed surfaces, but rarely
as files: seams and tile boundaries carry the same point twice under two indices, exporters
leave collapsed or repeated facets, STL shares no vertex at all, winding may be inside out or
mixed, and a facet or two can be missing. :func:`repair_mesh` undoes exactly these, in an
order where each step sees the previous one's result:

1. merge vertices closer than ``MERGE_TOLERANCE`` times the bounding-box diagonal (coincident
   by any measure of the body: no facet of a usable model is that small);
2. drop facets that repeat a vertex (collapsed by the merge) and facets that repeat another;
3. make the winding consistent across every edge (breadth-first over the facet adjacency);
4. fill holes of at most ``MAX_FILLED_HOLE_EDGES`` edges with a fan of facets;
5. turn every closed shell outward (positive signed volume).

What cannot be repaired is refused with one message: an edge shared by more than two facets,
a hole bigger than that, a surface that cannot be oriented, or a shell with no volume.
trimesh's own repair helpers need networkx, which cffdi does not depend on; these steps use
numpy and scipy only.
"""

from __future__ import annotations

import io
import logging
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.spatial import cKDTree

from cffdi.errors import ShapeModelError

logger = logging.getLogger(__name__)

#: Vertices closer than this times the bounding-box diagonal are one vertex. Published models
#: print 6-7 significant digits, so a seam's two copies agree to about 1e-7 of the body; the
#: finest models in use (millions of facets) have facets above 1e-4 of it.
MERGE_TOLERANCE: float = 1e-5

#: Holes with at most this many boundary edges are filled: a missing facet or two, or a gap
#: at a tile corner. Anything bigger is missing surface, which no filling would restore.
MAX_FILLED_HOLE_EDGES: int = 8

#: A shell must enclose at least this fraction of the cube of its diagonal (a sphere encloses
#: 0.1, a 10:1 cigar about 0.005): less is a flat or degenerate surface, not a body.
MIN_VOLUME_FRACTION: float = 1e-4

#: Larger coordinates have cubes (volumes) and squared distances beyond double precision.
MAX_COORDINATE: float = 1e100

_BINARY_STL_HEADER = 84
_BINARY_STL_FACET = 50
_ZERO_INDEX = re.compile(rb"^f\s(?:.*\s)?0(?:/|\s|$)", re.MULTILINE)

Faces = NDArray[np.int64]


@dataclass(frozen=True)
class ShapeRepair:
    """What :func:`repair_mesh` changed in a file's mesh; the tolerance is in the file's units."""

    merge_tolerance: float
    merged_vertices: int = 0
    degenerate_faces: int = 0
    duplicate_faces: int = 0
    unreferenced_vertices: int = 0
    filled_holes: int = 0
    added_faces: int = 0
    flipped_faces: int = 0

    @property
    def changed(self) -> bool:
        """Whether the mesh differs from the file's in anything but vertex numbering."""
        return any(
            (
                self.merged_vertices,
                self.degenerate_faces,
                self.duplicate_faces,
                self.unreferenced_vertices,
                self.filled_holes,
                self.flipped_faces,
            )
        )

    def summary(self) -> str:
        """One line for a log or a report, e.g. ``merged 96 coincident vertices, ...``."""
        parts = [
            f"merged {self.merged_vertices} coincident vertices" if self.merged_vertices else "",
            f"removed {self.degenerate_faces} degenerate faces" if self.degenerate_faces else "",
            f"removed {self.duplicate_faces} duplicate faces" if self.duplicate_faces else "",
            f"removed {self.unreferenced_vertices} unreferenced vertices"
            if self.unreferenced_vertices
            else "",
            f"filled {self.filled_holes} holes with {self.added_faces} faces"
            if self.filled_holes
            else "",
            f"reversed the winding of {self.flipped_faces} faces" if self.flipped_faces else "",
        ]
        done = [p for p in parts if p]
        return ", ".join(done) if done else "no repair needed"


def read_mesh(path: Path) -> trimesh.Trimesh:
    """The file's vertices and faces as written (no merging), or a ShapeModelError naming it."""
    kind = path.suffix.lower()[1:]
    data = path.read_bytes()
    _check_container(path, kind, data)
    try:
        loaded = trimesh.load(file_obj=io.BytesIO(data), file_type=kind, process=False)
    except Exception as exc:  # every parser fails in its own way; the path is what matters
        logger.debug("trimesh could not parse %s", path, exc_info=exc)
        raise ShapeModelError(
            f"{path}: not a readable {kind.upper()} mesh (the parser rejected its contents)"
        ) from exc
    if isinstance(loaded, trimesh.Scene):
        parts = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
        if not parts:
            raise ShapeModelError(f"{path}: file has no faces")
        mesh = trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]
    elif isinstance(loaded, trimesh.Trimesh):
        mesh = loaded
    else:
        raise ShapeModelError(f"{path}: file has no faces (read a {type(loaded).__name__})")
    if len(mesh.faces) == 0:
        raise ShapeModelError(f"{path}: file has no faces")
    return mesh


def _check_container(path: Path, kind: str, data: bytes) -> None:
    """Refuse what a parser would misread or fail on obscurely (binary junk, 0-based OBJ)."""
    if kind == "stl" and len(data) >= _BINARY_STL_HEADER:
        count = int.from_bytes(data[80:84], "little")
        if len(data) == _BINARY_STL_HEADER + _BINARY_STL_FACET * count:
            return
    if kind == "ply":
        if not data.startswith(b"ply"):
            raise ShapeModelError(f"{path}: not a PLY file (it does not start with 'ply')")
        return
    if b"\x00" in data or not _is_text(data):
        if kind == "stl":
            raise ShapeModelError(
                f"{path}: neither a binary STL (its size does not match its facet count) "
                "nor a text STL file"
            )
        raise ShapeModelError(f"{path}: not a text {kind.upper()} file (it holds binary data)")
    if kind == "obj" and (hit := _ZERO_INDEX.search(data)) is not None:
        line = data.count(b"\n", 0, hit.start()) + 1
        raise ShapeModelError(
            f"{path}: line {line} refers to vertex 0, but OBJ numbers vertices from 1 "
            "(a 0-based file: add 1 to every face index)"
        )


def _is_text(data: bytes) -> bool:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


def repair_mesh(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, ShapeRepair]:
    """A closed, outward-wound copy of ``mesh`` and what was changed to get it.

    Raises ShapeModelError (without a path: the caller adds it) for what cannot be repaired.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    if not np.all(np.isfinite(vertices)):
        bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
        raise ShapeModelError(f"{bad} vertices have non-finite coordinates")
    reach = float(np.abs(vertices).max()) if len(vertices) else 0.0
    if reach > MAX_COORDINATE:
        raise ShapeModelError(
            f"coordinates reach {reach:.3g} file units: the volume, their cube, would overflow"
        )
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ShapeModelError(f"face indices must lie in [0, {len(vertices)})")
    size = float(np.linalg.norm(np.ptp(vertices[np.unique(faces)], axis=0)))
    if size == 0.0:
        raise ShapeModelError("all vertices coincide")
    tolerance = MERGE_TOLERANCE * size

    faces, merged = _merge_coincident(vertices, faces, tolerance)
    collapsed = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2])
    collapsed |= faces[:, 2] == faces[:, 0]
    keep = ~collapsed
    repeated = _repeats_an_earlier_face(faces)
    duplicates = int(np.count_nonzero(keep & repeated))
    faces = faces[keep & ~repeated]
    if len(faces) == 0:
        raise ShapeModelError("no faces left once collapsed and repeated faces are dropped")
    used_before = len(np.unique(faces))

    _check_manifold(faces)
    as_read = faces
    faces = _orient_consistently(faces)
    faces, holes, added = _fill_small_holes(faces, vertices)
    _check_manifold(faces)
    faces = _turn_outward(faces, vertices)
    # Only whole rows are ever reversed, and reversing a triangle always changes its row.
    flipped = int(np.count_nonzero(np.any(faces[: len(as_read)] != as_read, axis=1)))

    used = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    repaired = trimesh.Trimesh(vertices=vertices[used], faces=remap[faces], process=False)
    report = ShapeRepair(
        merge_tolerance=tolerance,
        merged_vertices=merged,
        degenerate_faces=int(np.count_nonzero(collapsed)),
        duplicate_faces=duplicates,
        unreferenced_vertices=len(vertices) - merged - used_before,
        filled_holes=holes,
        added_faces=added,
        flipped_faces=flipped,
    )
    return repaired, report


def _merge_coincident(
    vertices: NDArray[np.float64], faces: Faces, tolerance: float
) -> tuple[Faces, int]:
    """Faces re-indexed so that each cluster of coincident vertices uses its lowest index."""
    pairs = cKDTree(vertices).query_pairs(tolerance, output_type="ndarray")
    if len(pairs) == 0:
        return faces, 0
    n = len(vertices)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    lowest = np.full(count, n, dtype=np.int64)
    np.minimum.at(lowest, labels, np.arange(n))
    return lowest[labels][faces], n - count


def _repeats_an_earlier_face(faces: Faces) -> NDArray[np.bool_]:
    """Faces whose three vertices an earlier face (in file order) already has."""
    corners = np.sort(faces, axis=1)
    order = np.lexsort((corners[:, 2], corners[:, 1], corners[:, 0]))  # stable: file order kept
    ranked = corners[order]
    repeated = np.zeros(len(faces), dtype=bool)
    repeated[order[1:]] = np.all(ranked[1:] == ranked[:-1], axis=1)
    return repeated


def _edges(faces: Faces) -> tuple[Faces, NDArray[np.int64], NDArray[np.int64]]:
    """Directed edges (3 per face, face-major), their face, and one key per undirected edge."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    owner = np.repeat(np.arange(len(faces)), 3)
    # One integer per undirected edge: a 1-D sort is several times faster than rows.
    key = np.minimum(directed[:, 0], directed[:, 1]) * (int(faces.max()) + 1)
    key += np.maximum(directed[:, 0], directed[:, 1])
    return directed, owner, key


def _edge_uses(key: NDArray[np.int64]) -> NDArray[np.int64]:
    """How many faces use each directed edge's undirected edge."""
    _, index, counts = np.unique(key, return_inverse=True, return_counts=True)
    return counts[index]


def _check_manifold(faces: Faces) -> None:
    _, counts = np.unique(_edges(faces)[2], return_counts=True)
    shared = int(np.count_nonzero(counts > 2))
    if shared:
        raise ShapeModelError(
            f"mesh is not a surface: {shared} edges are shared by more than two faces "
            "(non-manifold), which cannot be repaired"
        )


def _adjacency(faces: Faces) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """Pairs of faces sharing an edge, and whether they run along it in the same sense."""
    directed, owner, key = _edges(faces)
    order = np.argsort(key, kind="stable")
    same_edge = key[order][1:] == key[order][:-1]
    a, b = order[:-1][same_edge], order[1:][same_edge]
    same_sense = np.all(directed[a] == directed[b], axis=1)
    return owner[a], owner[b], same_sense


def _orient_consistently(faces: Faces) -> Faces:
    """Faces reversed where needed so neighbours traverse their shared edge in opposite senses.

    A breadth-first tree over the adjacency from one face per shell; a face is reversed when
    the edges on its path to the root disagree an odd number of times. The parities along the
    paths are summed by pointer jumping, so the cost is log(depth) vector passes.
    """
    fa, fb, same = _adjacency(faces)
    if not same.any():
        return faces
    n = len(faces)
    # Stored as 1 (agree) or 2 (disagree) so that no entry is an explicit zero.
    graph = coo_matrix((same.astype(np.int8) + 1, (fa, fb)), shape=(n, n)).tocsr()
    graph = (graph + graph.T).tocsr()
    _, shell = connected_components(graph, directed=False)
    parent = np.arange(n)
    for root in np.unique(shell, return_index=True)[1]:
        order, pred = breadth_first_order(graph, root, directed=False)
        parent[order[1:]] = pred[order[1:]]
    child = np.flatnonzero(parent != np.arange(n))
    flip = np.zeros(n, dtype=bool)
    flip[child] = np.asarray(graph[parent[child], child]).ravel() == 2
    up = parent
    while np.any(up[up] != up):
        flip = flip ^ flip[up]
        up = up[up]
    faces = np.where(flip[:, None], faces[:, ::-1], faces)
    if _adjacency(faces)[2].any():
        raise ShapeModelError("surface cannot be oriented (it is one-sided, like a Moebius strip)")
    return faces


def _fill_small_holes(faces: Faces, vertices: NDArray[np.float64]) -> tuple[Faces, int, int]:
    """Fans over the boundary loops of up to MAX_FILLED_HOLE_EDGES edges; refuses bigger ones."""
    directed, _, key = _edges(faces)
    boundary = directed[_edge_uses(key) == 1]
    if len(boundary) == 0:
        return faces, 0, 0
    following: dict[int, int] = {}
    pinched = False
    for u, v in boundary.tolist():
        pinched |= u in following
        following[u] = v
    loops: list[list[int]] = []
    seen: set[int] = set()
    for start in sorted(following):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        while (nxt := following.get(loop[-1])) is not None and nxt != start and nxt not in seen:
            loop.append(nxt)
            seen.add(nxt)
        pinched |= nxt != start
        loops.append(loop)
    largest = max(len(loop) for loop in loops)
    if pinched or largest > MAX_FILLED_HOLE_EDGES:
        perimeter = max(
            float(np.sum(np.linalg.norm(vertices[loop] - vertices[np.roll(loop, -1)], axis=1)))
            for loop in loops
        )
        raise ShapeModelError(
            f"mesh is not watertight: {len(boundary)} open edges in {len(loops)} holes, the "
            f"largest with {largest} edges and a perimeter of {perimeter:.4g} file units "
            f"(only holes of up to {MAX_FILLED_HOLE_EDGES} edges are filled)"
        )
    # The existing faces run along a loop u -> v; the patch must run v -> u to close it.
    patch = [(loop[0], loop[i + 1], loop[i]) for loop in loops for i in range(1, len(loop) - 1)]
    return np.vstack([faces, np.asarray(patch, dtype=np.int64)]), len(loops), len(patch)


def _turn_outward(faces: Faces, vertices: NDArray[np.float64]) -> Faces:
    """Each closed shell reversed if its signed volume is negative; flat shells refused."""
    fa, fb, _ = _adjacency(faces)
    n = len(faces)
    graph = coo_matrix((np.ones(len(fa)), (fa, fb)), shape=(n, n))
    count, shell = connected_components(graph, directed=False)
    tri = vertices[faces]
    signed = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    volume = np.bincount(shell, weights=signed, minlength=count)
    for k in range(count):
        corners = tri[shell == k].reshape(-1, 3)
        diagonal = float(np.linalg.norm(np.ptp(corners, axis=0)))
        if abs(volume[k]) < MIN_VOLUME_FRACTION * diagonal**3:
            which = f"shell {k + 1} of {count}" if count > 1 else "mesh"
            raise ShapeModelError(
                f"{which} encloses no volume ({abs(float(volume[k])):.3g} cubic file units "
                f"inside a diagonal of {diagonal:.4g}): a flat or collapsed surface is not a body"
            )
    inward = volume[shell] < 0.0
    return np.where(inward[:, None], faces[:, ::-1], faces)


__all__ = [
    "MAX_COORDINATE",
    "MAX_FILLED_HOLE_EDGES",
    "MERGE_TOLERANCE",
    "MIN_VOLUME_FRACTION",
    "ShapeRepair",
    "read_mesh",
    "repair_mesh",
]
