"""Which OpenCV detector the image-mode front-end uses: GFTT, FAST or ORB on rendered frames.

Run: ``PYTHONPATH=python build/<me>/venv/bin/python benchmarks/bench_detectors.py [--phases 6]``.

Frames are rendered like the default scenario (512 px, 30 degrees, 1 km, gain 550) at
``--phases`` orbit phases (the sun-terminator orbit: the lit fraction and the terminator's
place change with the phase), each from the nadir attitude and from one rolled and tilted
off it, with the sensor's read noise (N(0, 2^2) DN, rounded, clipped) added as
``apply_image_effects`` does. For every detector and frame it measures, against the landmarks
that are visible (projection on the image, facing the camera, not occluded: the rendered depth
at the landmark's pixel equals its camera-frame z) and, among those, lit (n.s > 0 and no cast
shadow):

- recall: fraction of the landmarks with a detection within 1.5 px of the projection;
- spurious: detections per frame with no visible landmark within 1.5 px (the background
  texture's corners: not wrong, but the association must reject them);
- localisation: median distance from a landmark's projection to its nearest detection, over
  the recalled landmarks;
- time: median wall-clock of the detection (and description, for FAST and ORB) per frame.

"cffdi" rows are the front-end's own C++ detector (``cffdi.detect_corners``: GFTT, block 5,
minimum distance 4 px, quality 0.01 unless stated, then Förstner's refinement, which fits a
corner and a round-blob model and keeps the better; see cpp/src/corners.cpp); the
others are Python's cv2, which may be a newer OpenCV than the C++ library links (4.6; GFTT,
cornerSubPix and FAST have not changed between them). It prints one table and never asserts a
time.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

import cffdi
from cffdi._core import ImageDetectionConfig, detect_corners
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

ROOT = Path(__file__).resolve().parents[1]
MATCH_RADIUS_PX = 1.5
READ_NOISE_DN = 2.0
#: The depth at a landmark's pixel may differ from its own z by the facet slope across half a
#: pixel (about 1 m at 1 km); an occluder is metres to tens of metres nearer.
DEPTH_TOLERANCE_M = 1.5

Points = NDArray[np.float64]
Detector = Callable[[NDArray[np.uint8]], Points]


def gftt(quality: float, subpixel: bool) -> Detector:
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 20, 0.01)

    def detect(image: NDArray[np.uint8]) -> Points:
        corners = cv2.goodFeaturesToTrack(
            image, maxCorners=1500, qualityLevel=quality, minDistance=4.0, blockSize=5
        )
        if corners is None:
            return np.zeros((0, 2))
        if subpixel:
            corners = cv2.cornerSubPix(image, corners, (2, 2), (-1, -1), criteria)
        return corners.reshape(-1, 2).astype(np.float64)

    return detect


def cffdi_gftt(subpixel: bool, **settings: float) -> Detector:
    """The front-end's own detector (C++: GFTT, then Förstner's corner-or-blob refinement)."""
    config = ImageDetectionConfig(subpixel=subpixel, **settings)  # type: ignore[arg-type]

    def detect(image: NDArray[np.uint8]) -> Points:
        return np.asarray(detect_corners(image, config))

    return detect


def fast(threshold: int) -> Detector:
    detector = cv2.FastFeatureDetector_create(threshold=threshold, nonmaxSuppression=True)
    descriptor = cv2.ORB_create()

    def detect(image: NDArray[np.uint8]) -> Points:
        keypoints = detector.detect(image, None)
        # The front-end would describe its keypoints for tracking; ORB's rBRIEF is the
        # descriptor OpenCV's main modules carry. It drops keypoints near the border.
        keypoints, _ = descriptor.compute(image, keypoints)
        return np.array([k.pt for k in keypoints], dtype=np.float64).reshape(-1, 2)

    return detect


def orb(fast_threshold: int) -> Detector:
    detector = cv2.ORB_create(nfeatures=1500, fastThreshold=fast_threshold)

    def detect(image: NDArray[np.uint8]) -> Points:
        keypoints, _ = detector.detectAndCompute(image, None)
        return np.array([k.pt for k in keypoints], dtype=np.float64).reshape(-1, 2)

    return detect


DETECTORS: dict[str, Detector] = {
    "cffdi GFTT +Förstner": cffdi_gftt(True),
    "cffdi GFTT": cffdi_gftt(False),
    "cffdi ... b=3 d=3 px": cffdi_gftt(True, block_size=3, min_distance_px=3.0),
    "GFTT q=0.01 +subpix": gftt(0.01, True),
    "GFTT q=0.01": gftt(0.01, False),
    "GFTT q=0.05 +subpix": gftt(0.05, True),
    "FAST t=10 +ORB desc": fast(10),
    "FAST t=20 +ORB desc": fast(20),
    "ORB fast_t=10": orb(10),
    "ORB fast_t=20": orb(20),
}


@dataclass
class Frame:
    image: NDArray[np.uint8]
    visible: Points  # (N, 2) projections of the visible landmarks
    lit: NDArray[np.bool_]  # (N,) those that are also lit


def visible_landmarks(
    sim: Simulation, position: Points, attitude: Points, depth: NDArray[np.float32]
) -> tuple[Points, NDArray[np.bool_]]:
    """Projections of the visible landmarks and, for each, whether it is lit."""
    lm = sim.landmarks
    cam = sim.camera
    p_c = cffdi.PinholeCamera.to_camera_frame(lm.points, position, attitude)
    uv = cam.project(p_c)
    in_fov = cam.in_fov(p_c)
    facing = np.einsum("ij,ij->i", lm.normals, position - lm.points) > 0.0
    keep = np.flatnonzero(in_fov & facing)
    cols = np.rint(uv[keep, 0]).astype(int)
    rows = np.rint(uv[keep, 1]).astype(int)
    d = depth[rows, cols].astype(np.float64)
    unoccluded = (d > 0) & (np.abs(d - p_c[keep, 2]) < DEPTH_TOLERANCE_M)
    keep = keep[unoccluded]
    sun = sim.sun_direction
    cos_sun = lm.normals[keep] @ sun
    origins = lm.points[keep] + 0.05 * lm.normals[keep]
    shadowed = sim.shape.mesh.ray.intersects_any(origins, np.broadcast_to(sun, origins.shape))
    return uv[keep], (cos_sun > 0.0) & ~shadowed


def make_frames(phases: int, seed: int) -> list[Frame]:
    base = load_scenario(ROOT / "scenarios" / "default.toml")
    sim0 = build_simulation(base)
    rng = np.random.default_rng(seed)
    # Rolled by 0.5 rad about the optical axis and tilted by about 2 degrees: the texture is
    # seen at another orientation and the body off-centre.
    offset = cffdi.quat_exp(np.array([0.03, -0.02, 0.5]))
    frames = []
    for k in range(phases):
        phase = 360.0 * k / phases
        sim = (
            sim0
            if k == 0
            else build_simulation(base.with_overrides({"orbit.phase_deg": phase}), shape=sim0.shape)
        )
        position = sim.initial_state[0:3]
        nadir = sim.initial_state[6:10]
        for attitude in (nadir, cffdi.quat_multiply(nadir, offset)):
            frame = sim.renderer.render(
                position, attitude, sim.sun_direction, gain=sim.scenario.camera.gain
            )
            noisy = frame.image + rng.normal(0.0, READ_NOISE_DN, frame.image.shape)
            image = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
            visible, lit = visible_landmarks(sim, position, attitude, frame.depth)
            frames.append(Frame(image, visible, lit))
    return frames


def score(detect: Detector, frames: list[Frame]) -> dict[str, float]:
    found = total = found_lit = total_lit = 0
    spurious: list[int] = []
    errors: list[float] = []
    times: list[float] = []
    detect(frames[0].image)  # warm-up
    for frame in frames:
        t0 = time.perf_counter()
        det = detect(frame.image)
        times.append(time.perf_counter() - t0)
        if len(det) == 0:
            total += len(frame.visible)
            total_lit += int(frame.lit.sum())
            continue
        dist, _ = cKDTree(det).query(frame.visible)
        hit = dist <= MATCH_RADIUS_PX
        found += int(hit.sum())
        total += len(frame.visible)
        found_lit += int((hit & frame.lit).sum())
        total_lit += int(frame.lit.sum())
        errors.extend(dist[hit].tolist())
        if len(frame.visible):
            near, _ = cKDTree(frame.visible).query(det)
            spurious.append(int((near > MATCH_RADIUS_PX).sum()))
        else:
            spurious.append(len(det))
    return {
        "recall": found / max(total, 1),
        "recall_lit": found_lit / max(total_lit, 1),
        "spurious": statistics.mean(spurious) if spurious else 0.0,
        "error_px": statistics.median(errors) if errors else float("nan"),
        "time_ms": 1e3 * statistics.median(times),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--phases", type=int, default=6, help="orbit phases (two frames each)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    args = parser.parse_args()
    cv2.setNumThreads(1)  # per-frame cost on one core, as the closed loop runs it
    frames = make_frames(args.phases, args.seed)
    visible = sum(len(f.visible) for f in frames)
    lit = sum(int(f.lit.sum()) for f in frames)
    print(
        f"{len(frames)} frames, cv2 {cv2.__version__}: {visible} visible landmarks "
        f"({visible / len(frames):.1f} per frame), {lit} of them lit"
    )
    header = (
        f"{'detector':<22} {'recall':>7} {'recall lit':>10} {'spurious/frame':>14} "
        f"{'median err px':>13} {'ms/frame':>9}"
    )
    print(header)
    print("-" * len(header))
    for name, detect in DETECTORS.items():
        s = score(detect, frames)
        print(
            f"{name:<22} {s['recall']:>7.3f} {s['recall_lit']:>10.3f} {s['spurious']:>14.1f} "
            f"{s['error_px']:>13.3f} {s['time_ms']:>9.2f}"
        )


if __name__ == "__main__":
    main()
