"""Renderer timing: per frame, per stage, with and without the bounding-sphere window.

Run: ``PYTHONPATH=python .venv/bin/python benchmarks/bench_render.py [--frames 20]``.

Prints the median over ``--frames`` frames (after warm-up) of the whole frame and of its three
stages (primary rays, shadow rays, shading) at 512x512 (1 and 3 km) and 1024x1024 (1 km) from
a nadir view, with the window the bounding sphere allows and with rays through every pixel;
then the primary rays of one frame traced by trimesh's own ``mesh.ray.intersects_location``
as a peer, and, if OpenCV is importable, how many FAST/GFTT/ORB keypoints the 512 px frame at
1 km gives and how many visible landmarks have one within 1.5 px. It never asserts a time.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np
from scipy.spatial.transform import Rotation

import cffdi
from cffdi.world import (
    AlbedoModel,
    Landmarks,
    RenderedFrame,
    Renderer,
    ShapeModel,
    generate_apophis_like,
    quaternion_to_matrix,
    sample_landmarks,
)

POSITION = np.array([0.0, 0.0, 1000.0])
SUN = np.array([1.0, 0.3, 1.0]) / math.sqrt(2.09)


def make_camera(size: int, fov_deg: float = 30.0) -> cffdi.PinholeCamera:
    return cffdi.PinholeCamera.from_fov(size, size, math.radians(fov_deg), 0.01)


def nadir_quaternion(position: np.ndarray) -> np.ndarray:
    """Camera z at the centre of mass, x along A's x (columns x_c, y_c, z_c in A)."""
    z_c = -position / np.linalg.norm(position)
    x_c = np.cross([0.0, 1.0, 0.0], z_c)
    x_c /= np.linalg.norm(x_c)
    xyzw = Rotation.from_matrix(np.column_stack([x_c, np.cross(z_c, x_c), z_c])).as_quat()
    return np.array([xyzw[3], *xyzw[:3]])


def time_frames(
    renderer: Renderer, position: np.ndarray, frames: int, use_window: bool
) -> dict[str, float]:
    """Median seconds of the whole render and of each stage over ``frames`` frames."""
    q = nadir_quaternion(position)
    for _ in range(3):
        renderer.render(position, q, SUN, use_window=use_window)
    totals: list[float] = []
    stages: dict[str, list[float]] = {"primary": [], "shadow": [], "shading": []}
    for _ in range(frames):
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        renderer.render(position, q, SUN, use_window=use_window, timings=timings)
        totals.append(time.perf_counter() - t0)
        for key in stages:
            stages[key].append(timings[key])
    out = {key: statistics.median(v) for key, v in stages.items()}
    out["total"] = statistics.median(totals)
    return out


def trimesh_primary(
    shape: ShapeModel, renderer: Renderer, frame: RenderedFrame, position: np.ndarray
) -> float:
    """Seconds for trimesh's intersects_location on the same primary rays (window only)."""
    row0, row1, col0, col1 = frame.window
    q = nadir_quaternion(position)
    rot = quaternion_to_matrix(q)
    cols, rows = np.meshgrid(np.arange(col0, col1), np.arange(row0, row1))
    dirs_c = np.stack(
        [
            (cols - renderer.cx) / renderer.fx,
            (rows - renderer.cy) / renderer.fy,
            np.ones(cols.shape),
        ],
        axis=-1,
    ).reshape(-1, 3)
    dirs = dirs_c @ rot.T
    origins = np.broadcast_to(position, dirs.shape).copy()
    t0 = time.perf_counter()
    shape.mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    return time.perf_counter() - t0


def opencv_report(renderer: Renderer, landmarks: Landmarks, frame: RenderedFrame) -> None:
    try:
        import cv2  # optional peer, only for this report
    except ImportError:
        print("opencv: not installed (pip install opencv-python-headless for this section)")
        return
    q = nadir_quaternion(POSITION)
    pc = (landmarks.points - POSITION) @ quaternion_to_matrix(q)
    u = renderer.fx * pc[:, 0] / pc[:, 2] + renderer.cx
    v = renderer.fy * pc[:, 1] / pc[:, 2] + renderer.cy
    to_cam = POSITION - landmarks.points
    view_cos = np.einsum("ij,ij->i", landmarks.normals, to_cam) / np.linalg.norm(to_cam, axis=1)
    inside = (u > 4) & (u < renderer.width - 5) & (v > 4) & (v < renderer.height - 5)
    idx = np.flatnonzero(inside & (view_cos > 0.5) & (landmarks.normals @ SUN > 0.2))
    ui, vi = np.rint(u[idx]).astype(int), np.rint(v[idx]).astype(int)
    image = frame.image
    depth_ok = np.abs(frame.depth[vi, ui] - pc[idx, 2]) < 2.0  # not hidden
    ring = np.array(
        [image[r - 3 : r + 4, c - 3 : c + 4].max() for r, c in zip(vi, ui, strict=True)]
    )
    idx = idx[depth_ok & (ring > 30)]  # the pit is dark by design; a dark ring means shadow
    detectors = {
        "FAST(t=20)": [k.pt for k in cv2.FastFeatureDetector_create(threshold=20).detect(image)],
        "GFTT(q=0.01)": cv2.goodFeaturesToTrack(image, 5000, 0.01, 3).reshape(-1, 2).tolist(),
        "ORB(n=3000)": [k.pt for k in cv2.ORB_create(3000).detect(image)],
    }
    print(f"opencv {cv2.__version__}: {len(idx)} landmarks visible (<60 deg) and sunlit")
    for name, pts in detectors.items():
        p = np.asarray(pts, dtype=float)
        d = np.min(np.hypot(p[:, None, 0] - u[idx][None], p[:, None, 1] - v[idx][None]), axis=0)
        print(
            f"  {name:13s} {len(p):5d} keypoints; landmarks with one within 1.5 px: "
            f"{np.mean(d <= 1.5):.0%}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args()

    threads = {k: os.environ.get(k, "unset") for k in ("OMP_NUM_THREADS", "TBB_NUM_THREADS")}
    print(
        f"cores: os.cpu_count()={os.cpu_count()}, usable={len(os.sched_getaffinity(0))}; "
        f"{threads}; embreex traces on the calling thread"
    )
    t0 = time.perf_counter()
    shape = generate_apophis_like()
    t1 = time.perf_counter()
    landmarks = sample_landmarks(shape, count=400, seed=1, min_separation_m=10.0)
    albedo = AlbedoModel(shape, landmarks, seed=2)
    t2 = time.perf_counter()
    print(
        f"setup: shape {t1 - t0:.2f} s ({len(shape.mesh.faces)} faces), "
        f"landmarks + albedo {t2 - t1:.2f} s"
    )

    renderers: dict[int, Renderer] = {}
    for size, range_m in ((512, 1000.0), (512, 3000.0), (1024, 1000.0)):
        if size not in renderers:
            t3 = time.perf_counter()
            renderers[size] = Renderer(shape, albedo, make_camera(size))
            print(f"\nRenderer() at {size}x{size}: {time.perf_counter() - t3:.2f} s")
        renderer = renderers[size]
        position = np.array([0.0, 0.0, range_m])
        frame = renderer.render(position, nadir_quaternion(position), SUN)
        row0, row1, col0, col1 = frame.window
        hits = int(np.count_nonzero(frame.depth))
        print(
            f"{size}x{size} at {range_m / 1e3:.0f} km: window {row1 - row0}x{col1 - col0} px,"
            f" {hits} hits ({hits / size**2:.0%} of the frame)"
        )
        results = {w: time_frames(renderer, position, args.frames, w) for w in (True, False)}
        for use_window, t in results.items():
            label = "window" if use_window else "full  "
            print(
                f"  {label}: total {1e3 * t['total']:6.1f} ms = primary "
                f"{1e3 * t['primary']:5.1f} + shadow {1e3 * t['shadow']:5.1f} + shading "
                f"{1e3 * t['shading']:5.1f} ms (median of {args.frames})"
            )
        ours = results[True]["primary"]
        peer = min(trimesh_primary(shape, renderer, frame, position) for _ in range(3))
        print(
            f"  peer: trimesh intersects_location, same primary rays: {1e3 * peer:.1f} ms "
            f"({peer / ours:.1f}x our primary stage)"
        )
        if size == 512 and range_m == 1000.0:
            opencv_report(renderer, landmarks, frame)


if __name__ == "__main__":
    main()
