"""Loading shape models as published: what is repaired, and what is refused."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest
import trimesh

from cffdi.errors import ShapeModelError
from cffdi.world import ShapeRepair, load_shape
from cffdi.world.mesh_repair import MAX_FILLED_HOLE_EDGES, repair_mesh

RADIUS_KM = 0.2


@pytest.fixture(scope="module")
def sphere() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=3, radius=RADIUS_KM)


def write_pds_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """The layout of a PDS plate model: comments, E14.6 kilometres, 1-based facets, CRLF."""
    lines = ["# test body, units km", "# vertices then facets"]
    lines += [f"v {x:14.6e} {y:14.6e} {z:14.6e}" for x, y, z in vertices]
    lines += [f"f {a:5d} {b:5d} {c:5d}" for a, b, c in faces + 1]
    path.write_bytes(("\r\n".join(lines) + "\r\n").encode("ascii"))


def split_along_seam(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray, int]:
    """Give the faces above z = 0 their own copies of the vertices they share with the rest.

    That is what a file written tile by tile (or a UV seam) looks like: one point, two indices.
    The copies are moved by 1e-9 km, the size of a last printed digit, so merging needs a
    tolerance rather than exact equality.
    """
    faces = np.asarray(mesh.faces).copy()
    upper = mesh.triangles_center[:, 2] > 0.0
    shared = np.intersect1d(np.unique(faces[upper]), np.unique(faces[~upper]))
    copies = np.arange(len(mesh.vertices), len(mesh.vertices) + len(shared))
    remap = np.arange(len(mesh.vertices))
    remap[shared] = copies
    faces[upper] = remap[faces[upper]]
    vertices = np.vstack([mesh.vertices, mesh.vertices[shared] + 1e-9])
    return vertices, faces, len(shared)


def test_seam_duplicates_are_merged(sphere, tmp_path, caplog):
    vertices, faces, duplicated = split_along_seam(sphere)
    split = trimesh.Trimesh(vertices, faces, process=False)
    assert not split.is_watertight  # as the file stands, the seam is open
    path = tmp_path / "seamed.obj"
    write_pds_obj(path, vertices, faces)
    with caplog.at_level(logging.INFO, logger="cffdi.world.shape"):
        loaded = load_shape(path, scale=1000.0)
    assert loaded.repair == ShapeRepair(
        merge_tolerance=loaded.repair.merge_tolerance, merged_vertices=duplicated
    )
    assert loaded.mesh.is_watertight and loaded.mesh.is_winding_consistent
    assert len(loaded.mesh.vertices) == len(sphere.vertices)
    assert loaded.volume_m3 == pytest.approx(sphere.volume * 1e9, rel=1e-5)
    assert f"merged {duplicated} coincident vertices" in caplog.text
    assert "seamed.obj" in caplog.text


def test_clean_file_needs_no_repair(sphere, tmp_path):
    path = tmp_path / "clean.obj"
    write_pds_obj(path, sphere.vertices, sphere.faces)
    repair = load_shape(path).repair
    assert repair is not None and not repair.changed
    assert repair.summary() == "no repair needed"


def test_reversed_patch_is_turned_back(sphere, tmp_path):
    faces = np.asarray(sphere.faces).copy()
    patch = sphere.triangles_center[:, 0] > 0.12  # a cap of faces, wound inward
    faces[patch] = faces[patch, ::-1]
    path = tmp_path / "patch.obj"
    write_pds_obj(path, sphere.vertices, faces)
    loaded = load_shape(path)
    assert loaded.repair.flipped_faces == int(np.count_nonzero(patch))
    assert loaded.mesh.is_winding_consistent
    assert loaded.volume_m3 == pytest.approx(sphere.volume, rel=1e-5)
    # Outward, face for face (to the file's 7 printed digits).
    np.testing.assert_allclose(loaded.mesh.face_normals, sphere.face_normals, atol=1e-4)


def test_inside_out_file_is_turned_outward(sphere, tmp_path):
    path = tmp_path / "inside_out.obj"
    write_pds_obj(path, sphere.vertices, np.asarray(sphere.faces)[:, ::-1])
    loaded = load_shape(path)
    assert loaded.repair.flipped_faces == len(sphere.faces)
    assert loaded.volume_m3 == pytest.approx(sphere.volume, rel=1e-5)


def test_degenerate_and_repeated_faces_are_dropped(sphere, tmp_path):
    faces = np.asarray(sphere.faces)
    extra = np.array([faces[5], faces[9][[1, 2, 0]], [3, 3, 7]])
    path = tmp_path / "extra.obj"
    write_pds_obj(path, sphere.vertices, np.vstack([faces, extra]))
    repair = load_shape(path).repair
    assert (repair.duplicate_faces, repair.degenerate_faces) == (2, 1)
    assert repair.flipped_faces == 0


def test_unreferenced_vertices_are_dropped(sphere):
    # trimesh's OBJ reader already drops them; a PLY or a mesh built in memory keeps them.
    stray = np.vstack([sphere.vertices, [[5.0, 5.0, 5.0]]])
    repaired, report = repair_mesh(trimesh.Trimesh(stray, sphere.faces, process=False))
    assert report.unreferenced_vertices == 1
    assert len(repaired.vertices) == len(sphere.vertices)


def test_big_hole_is_refused_with_its_size(sphere, tmp_path):
    keep = sphere.triangles_center[:, 2] < 0.8 * RADIUS_KM  # a polar cap is missing
    path = tmp_path / "open.obj"
    write_pds_obj(path, sphere.vertices, np.asarray(sphere.faces)[keep])
    with pytest.raises(ShapeModelError, match=r"open\.obj: mesh is not watertight") as info:
        load_shape(path)
    message = str(info.value)
    assert "1 holes" in message and f"up to {MAX_FILLED_HOLE_EDGES} edges" in message


def test_flat_mesh_is_refused(tmp_path):
    # A closed tetrahedron whose four corners lie in one plane: every face has area, none is
    # repeated, every edge is shared by two faces, and it holds nothing.
    corners = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.3, 0.0]])
    path = tmp_path / "flat.obj"
    write_pds_obj(path, corners, np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]))
    with pytest.raises(ShapeModelError, match=r"flat\.obj: mesh encloses no volume"):
        load_shape(path)


def test_squashed_sphere_is_refused(sphere, tmp_path):
    # Squashed flat, its two halves merge into one open disc: refused as such.
    path = tmp_path / "squashed.obj"
    write_pds_obj(path, np.asarray(sphere.vertices) * np.array([1.0, 1.0, 0.0]), sphere.faces)
    with pytest.raises(ShapeModelError, match=r"squashed\.obj: mesh is not watertight"):
        load_shape(path)


def test_non_manifold_edge_is_refused(sphere, tmp_path):
    a, b = np.asarray(sphere.faces)[0, :2]
    vertices = np.vstack([sphere.vertices, [[1.0, 1.0, 1.0]]])
    fin = np.array([[a, b, len(sphere.vertices)]])
    path = tmp_path / "fin.obj"
    write_pds_obj(path, vertices, np.vstack([sphere.faces, fin]))
    with pytest.raises(ShapeModelError, match=r"fin\.obj: .*1 edges are shared by more than two"):
        load_shape(path)


def test_zero_based_obj_is_refused(tmp_path):
    path = tmp_path / "zero.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 0 2 1\nf 0 1 3\nf 1 2 3\nf 0 3 2\n")
    with pytest.raises(ShapeModelError, match=r"zero\.obj: line 5 refers to vertex 0"):
        load_shape(path)


def test_index_out_of_range_is_refused(tmp_path):
    path = tmp_path / "range.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(ShapeModelError, match=r"range\.obj: not a readable OBJ mesh"):
        load_shape(path)


def test_non_finite_vertex_is_refused(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v 0 0 0\nv 1 0 nan\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n")
    with pytest.raises(ShapeModelError, match=r"nan\.obj: 1 vertices have non-finite"):
        load_shape(path)


def test_binary_stl_is_welded(sphere, tmp_path):
    path = tmp_path / "body.stl"
    sphere.export(path)  # STL stores three vertices per facet, shared by none
    loaded = load_shape(path)
    assert loaded.repair.merged_vertices == 3 * len(sphere.faces) - len(sphere.vertices)
    assert loaded.mesh.is_watertight
    assert loaded.volume_m3 == pytest.approx(sphere.volume, rel=1e-5)


def test_repair_is_deterministic(sphere):
    vertices, faces, _ = split_along_seam(sphere)
    rng = np.random.default_rng(3)
    faces = faces[rng.permutation(len(faces))]
    flip = rng.uniform(size=len(faces)) < 0.3
    faces[flip] = faces[flip, ::-1]
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    first, report = repair_mesh(mesh)
    again, report_again = repair_mesh(mesh)
    assert report == report_again
    np.testing.assert_array_equal(first.faces, again.faces)
    assert first.is_winding_consistent and first.volume > 0.0
    assert first.volume == pytest.approx(sphere.volume, rel=1e-6)
