"""The simulated world: the asteroid's shape, its landmarks and albedo, and rendered images.

Python on trimesh and embree, in the C++ core's conventions; the C++ core never depends on
it. Typical use::

    shape = generate_apophis_like(seed=0)
    landmarks = sample_landmarks(shape, count=400, seed=1)
    renderer = Renderer(shape, AlbedoModel(shape, landmarks, seed=2), camera)
    frame = renderer.render(position, quaternion, sun_direction)
"""

from cffdi.world.albedo import ALBEDO_MAX, ALBEDO_MIN, AlbedoModel, fractal_noise
from cffdi.world.bodies import generate_contact_binary, generate_pitted_body
from cffdi.world.exposure import blur_streak_px, render_exposure, subframe_count
from cffdi.world.landmarks import LANDMARK_ALBEDO_RANGE, Landmarks, sample_landmarks
from cffdi.world.mesh_repair import ShapeRepair
from cffdi.world.orbit import OrbitState, initial_state, orbit_plane_basis, sun_terminator_orbit
from cffdi.world.render import (
    DEFAULT_GAIN,
    QUATERNION_NORM_TOLERANCE,
    CameraLike,
    RenderedFrame,
    Renderer,
)
from cffdi.world.shape import (
    DEFAULT_BULK_DENSITY_KG_M3,
    GRAVITATIONAL_CONSTANT,
    ShapeModel,
    generate_apophis_like,
    load_shape,
)

__all__ = [
    "ALBEDO_MAX",
    "ALBEDO_MIN",
    "DEFAULT_BULK_DENSITY_KG_M3",
    "DEFAULT_GAIN",
    "GRAVITATIONAL_CONSTANT",
    "LANDMARK_ALBEDO_RANGE",
    "QUATERNION_NORM_TOLERANCE",
    "AlbedoModel",
    "CameraLike",
    "Landmarks",
    "OrbitState",
    "RenderedFrame",
    "Renderer",
    "ShapeModel",
    "ShapeRepair",
    "blur_streak_px",
    "fractal_noise",
    "generate_apophis_like",
    "generate_contact_binary",
    "generate_pitted_body",
    "initial_state",
    "load_shape",
    "orbit_plane_basis",
    "render_exposure",
    "sample_landmarks",
    "subframe_count",
    "sun_terminator_orbit",
]
