"""Perspective camera: pinhole or thin lens, with ray differentials.

Parameters
    ==============  ==============  ==========  ======================================
    field           type            default     meaning
    ==============  ==============  ==========  ======================================
    eye             3 floats        (0, 0, 0)   Centre of projection (of the lens).
    look_at         3 floats        (0, 0, -1)  A point on the optical axis.
    up              3 floats        (0, 1, 0)   Up hint, orthogonalised to the view.
    fov             float           45.0        Field of view in degrees, in (0, 180).
    fov_axis        str             "smaller"   Axis ``fov`` spans: "x", "y", "smaller"
                                                (pbrt: the shorter side), "larger" or
                                                "diagonal" (as Mitsuba).
    resolution      (int, int)      (256, 256)  Image (width, height) in pixels.
    lens_radius     float           0.0         0 = pinhole; > 0 = thin lens.
    focus_distance  float or None   None        Distance of the plane of focus along
                                                the optical axis; None = the distance
                                                from eye to look_at.
    ==============  ==============  ==========  ======================================

Conventions
    World space is right-handed. Film coordinates ``(fx, fy)`` are continuous pixels of
    the *full* image: x right, y down, ``(0, 0)`` the top-left corner, pixel ``(i, j)``
    centred at ``(i + 0.5, j + 0.5)``. The image is not mirrored: what is on the viewer's
    right is on the image's right (a camera at (0, 1, 6.8) looking at (0, 1, 0) with up
    +y sees world +x on the right and +y at the top). Pixels are square.

    Camera space follows Mitsuba 3: the camera looks along local **+z**, local +y is up
    and local **+x points left** (so the camera-to-world matrix is a proper rotation,
    ``left = up x forward``). :meth:`PerspectiveCamera.to_world` and
    :meth:`PerspectiveCamera.from_matrix` use this convention, so a Mitsuba sensor's
    ``to_world`` matrix (e.g. Bitterli's Cornell box, columns (-1,0,0), (0,1,0),
    (0,0,-1), (0,1,6.8)) loads unchanged.

Thin lens
    The lens is a disk of radius ``lens_radius`` centred at ``eye``, perpendicular to the
    optical axis; points at distance ``focus_distance`` *along the axis* are in focus.
    A ray leaves the lens point ``eye + lens_radius * (lx * right + ly * up)``, with
    ``(lx, ly)`` the concentric disk warp of the lens sample, towards the point where
    the pinhole ray of the same film point meets the plane of focus (pbrt-v4, 5.2.3).

Ray differentials
    :func:`generate_ray` also returns the rays through film points ``(fx + 1, fy)`` and
    ``(fx, fy + 1)`` with the same lens sample: one-pixel offset rays, as pbrt-v4
    ``PerspectiveCamera::GenerateRayDifferential`` (section 5.2.2 and 5.2.3; for the thin
    lens the offset rays pass through their own points on the plane of focus).

Parameter array (``params()``, ``SceneData.camera``), ``CAMERA_PARAMS`` = 32 float64
    =======  =====================================================================
    index    contents
    =======  =====================================================================
    0..2     eye
    3..5     right: unit world vector of image +x
    6..8     up: unit world vector of image -y (orthogonalised)
    9..11    forward: unit viewing direction
    12, 13   tan_x, tan_y: half width and half height of the image plane at unit
             distance ahead
    14, 15   width, height in pixels
    16       lens_radius (0 for a pinhole)
    17       focus_distance
    18..20   corner = forward - tan_x * right + tan_y * up: the (unnormalised)
             direction to film point (0, 0), with unit forward component
    21..23   step_x = right * 2 tan_x / width: change of that direction per pixel in x
    24..26   step_y = -up * 2 tan_y / height: the same per pixel in y
    27..31   reserved, 0
    =======  =====================================================================

The direction to film point ``(fx, fy)`` is then ``corner + fx * step_x + fy * step_y``:
two multiply-adds and a normalisation per ray.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.scene_data import CAMERA_PARAMS
from luxel.util.jit import device
from luxel.util.limits import MAX_PIXELS, MAX_SIDE
from luxel.util.sampling import sample_uniform_disk_concentric
from luxel.util.vecmath import add, madd, normalize, sub

__all__ = [
    "FOV_AXES",
    "HEIGHT",
    "PerspectiveCamera",
    "WIDTH",
    "camera_resolution",
    "generate_ray",
]

#: Offsets in the camera row (layout: module docstring).
EYE, RIGHT, UP, FORWARD = 0, 3, 6, 9
TAN_X, TAN_Y, WIDTH, HEIGHT = 12, 13, 14, 15
LENS_RADIUS, FOCUS_DISTANCE = 16, 17
CORNER, STEP_X, STEP_Y = 18, 21, 24

Vec3 = tuple[float, float, float]
FovAxis = Literal["x", "y", "smaller", "larger", "diagonal"]

#: Accepted values of ``fov_axis``.
FOV_AXES = ("x", "y", "smaller", "larger", "diagonal")

# An up hint with sin(angle to the view) below this (0.2 arc seconds) counts as parallel.
_PARALLEL_EPS = 1e-6
# Orthonormality tolerance for ``from_matrix``: scene files print about 7 digits.
_MATRIX_EPS = 1e-4


#: Largest camera coordinate accepted (float32's range is ~3.4e38).
MAX_COORDINATE = 1e30


def _number(value: object, name: str) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise LuxelError(
            f"{name} must be a number, got {value!r}", element=name
        ) from None


def _vec3(value: object, name: str) -> Vec3:
    try:
        v = tuple(float(c) for c in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise LuxelError(
            f"{name} must be 3 numbers, got {value!r}", element=name
        ) from None
    if len(v) != 3 or not all(math.isfinite(c) for c in v):
        raise LuxelError(f"{name} must be 3 finite numbers, got {value!r}", element=name)
    if max(map(abs, v)) > MAX_COORDINATE:
        # The camera's frame squares these (norms, cross products), and the kernels
        # trace in float32: beyond this nothing about the view is representable.
        raise LuxelError(
            f"{name} must be within +-{MAX_COORDINATE:g}, got {value!r}", element=name
        )
    return v  # type: ignore[return-value]


@dataclass(frozen=True)
class PerspectiveCamera:
    """A pinhole (``lens_radius == 0``) or thin-lens perspective camera.

    See the module documentation for the fields, conventions and the parameter layout.
    Fields are validated on construction; bad values raise :class:`LuxelError`.
    """

    eye: Vec3 = (0.0, 0.0, 0.0)  # centre of projection
    look_at: Vec3 = (0.0, 0.0, -1.0)  # a point on the optical axis
    up: Vec3 = (0.0, 1.0, 0.0)  # up hint, need not be orthogonal to the view
    fov: float = 45.0  # degrees, along fov_axis
    fov_axis: FovAxis = "smaller"  # pbrt: the image's shorter side
    resolution: tuple[int, int] = (256, 256)  # (width, height) in pixels
    lens_radius: float = 0.0  # 0 = pinhole
    focus_distance: float | None = None  # None = |look_at - eye|

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "eye", _vec3(self.eye, "eye"))
        put(self, "look_at", _vec3(self.look_at, "look_at"))
        put(self, "up", _vec3(self.up, "up"))

        fov = _number(self.fov, "fov")
        if not (0.0 < fov < 180.0):
            raise LuxelError(
                f"fov must be in (0, 180) degrees, got {self.fov!r}", element="fov"
            )
        put(self, "fov", fov)
        if self.fov_axis not in FOV_AXES:
            raise LuxelError(
                f"fov_axis must be one of {', '.join(FOV_AXES)}, got {self.fov_axis!r}",
                element="fov_axis",
            )

        try:
            width, height = (operator.index(n) for n in self.resolution)
        except (TypeError, ValueError):
            raise LuxelError(
                f"resolution must be two integers, got {self.resolution!r}",
                element="resolution",
            ) from None
        if width <= 0 or height <= 0:
            raise LuxelError(
                f"resolution must be positive, got {self.resolution!r}",
                element="resolution",
            )
        if max(width, height) > MAX_SIDE or width * height > MAX_PIXELS:
            raise LuxelError(
                f"resolution {width}x{height} is beyond the limits ({MAX_SIDE} pixels "
                f"a side, {MAX_PIXELS} pixels in all)",
                element="resolution",
            )
        put(self, "resolution", (width, height))

        lens_radius = _number(self.lens_radius, "lens_radius")
        if not (math.isfinite(lens_radius) and lens_radius >= 0.0):
            raise LuxelError(
                f"lens_radius must be >= 0, got {self.lens_radius!r}",
                element="lens_radius",
            )
        put(self, "lens_radius", lens_radius)

        view = np.subtract(self.look_at, self.eye)
        distance = float(np.linalg.norm(view))
        if distance == 0.0:
            raise LuxelError("eye and look_at coincide", element="look_at")
        up_len = float(np.linalg.norm(self.up))
        if up_len == 0.0 or np.linalg.norm(np.cross(self.up, view)) <= (
            _PARALLEL_EPS * up_len * distance
        ):
            raise LuxelError(
                f"up {self.up} is zero or parallel to the viewing direction", element="up"
            )

        if self.focus_distance is None:
            put(self, "focus_distance", distance)
        else:
            focus = _number(self.focus_distance, "focus_distance")
            if not (math.isfinite(focus) and focus > 0.0):
                raise LuxelError(
                    f"focus_distance must be > 0, got {self.focus_distance!r}",
                    element="focus_distance",
                )
            put(self, "focus_distance", focus)

    # ---- Derived state (computed here only) ------------------------------------------

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World unit vectors ``(right, up, forward)`` of the image, each (3,) float64.

        ``right`` is image +x, ``up`` image -y; ``right = forward x up`` (right-handed).
        """
        forward = np.subtract(self.look_at, self.eye)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return right, up, forward

    def tan_half_fov(self) -> tuple[float, float]:
        """``(tan_x, tan_y)``: half extent of the image plane at unit distance ahead."""
        width, height = self.resolution
        t = math.tan(math.radians(self.fov) * 0.5)
        axis = self.fov_axis
        if axis == "smaller":
            axis = "x" if width <= height else "y"
        elif axis == "larger":
            axis = "x" if width >= height else "y"
        if axis == "x":
            return t, t * height / width
        if axis == "y":
            return t * width / height, t
        diagonal = math.hypot(width, height)  # "diagonal"
        return t * width / diagonal, t * height / diagonal

    def with_resolution(self, resolution: tuple[int, int]) -> PerspectiveCamera:
        """This camera with another image size, the field of view kept on the same axis.

        ``"smaller"`` and ``"larger"`` are resolved against the current resolution
        first, so a change of aspect ratio never moves ``fov`` to the other axis.
        """
        width, height = self.resolution
        axis = self.fov_axis
        if axis == "smaller":
            axis = "x" if width <= height else "y"
        elif axis == "larger":
            axis = "x" if width >= height else "y"
        return dataclasses.replace(
            self, resolution=(int(resolution[0]), int(resolution[1])), fov_axis=axis
        )

    def to_world(self) -> np.ndarray:
        """Camera-to-world matrix, (4, 4) float64, Mitsuba convention.

        Columns are (left, up, forward, eye): the camera looks along local +z.
        """
        right, up, forward = self.frame()
        m = np.eye(4)
        m[:3, 0] = -right
        m[:3, 1] = up
        m[:3, 2] = forward
        m[:3, 3] = self.eye
        return m

    @classmethod
    def from_matrix(
        cls,
        m: Sequence[Sequence[float]] | np.ndarray,
        fov: float,
        *,
        fov_axis: FovAxis = "smaller",
        resolution: tuple[int, int] = (256, 256),
        lens_radius: float = 0.0,
        focus_distance: float | None = None,
    ) -> PerspectiveCamera:
        """A camera from a camera-to-world matrix in Mitsuba's convention.

        Parameters
        ----------
        m : (4, 4) array-like
            Columns (left, up, forward, eye): the camera looks along local +z, local +x
            is the image's left. The 3x3 part must be a rotation, optionally times a
            uniform scale; a mirroring or shearing matrix raises :class:`LuxelError`.
        fov, fov_axis, resolution, lens_radius
            As the fields of the same names.
        focus_distance : float, optional
            Required when ``lens_radius > 0`` (a matrix has no look-at point).
        """
        try:
            a = np.asarray(m, dtype=np.float64)
        except (TypeError, ValueError):
            raise LuxelError(
                "camera matrix must be 4x4 numbers", element="to_world"
            ) from None
        if a.shape != (4, 4) or not np.all(np.isfinite(a)):
            raise LuxelError(
                "camera matrix must be 4x4 finite numbers", element="to_world"
            )
        if not np.allclose(a[3], (0.0, 0.0, 0.0, 1.0)):
            raise LuxelError(
                "camera matrix has a projective last row", element="to_world"
            )
        basis = a[:3, :3]
        lengths = np.linalg.norm(basis, axis=0)
        if np.any(lengths == 0.0):
            raise LuxelError("camera matrix is singular", element="to_world")
        r = basis / lengths
        if not (
            np.allclose(r.T @ r, np.eye(3), atol=_MATRIX_EPS)
            and np.allclose(lengths, lengths[0], rtol=_MATRIX_EPS)
        ):
            raise LuxelError(
                "camera matrix must be a rotation (times a uniform scale)",
                element="to_world",
            )
        if np.linalg.det(r) < 0.0:
            raise LuxelError("camera matrix mirrors the image", element="to_world")
        if lens_radius > 0.0 and focus_distance is None:
            raise LuxelError(
                "a thin-lens camera given by a matrix needs focus_distance",
                element="focus_distance",
            )
        eye = a[:3, 3]
        return cls(
            eye=tuple(eye),  # type: ignore[arg-type]
            look_at=tuple(eye + r[:, 2]),  # type: ignore[arg-type]
            up=tuple(r[:, 1]),  # type: ignore[arg-type]
            fov=fov,
            fov_axis=fov_axis,
            resolution=resolution,
            lens_radius=lens_radius,
            focus_distance=focus_distance,
        )

    def params(self) -> np.ndarray:
        """Kernel-side parameters, (CAMERA_PARAMS,) float64 (layout: module docstring)."""
        right, up, forward = self.frame()
        tan_x, tan_y = self.tan_half_fov()
        width, height = self.resolution
        p = np.zeros(CAMERA_PARAMS)
        p[EYE : EYE + 3] = self.eye
        p[RIGHT : RIGHT + 3] = right
        p[UP : UP + 3] = up
        p[FORWARD : FORWARD + 3] = forward
        p[TAN_X] = tan_x
        p[TAN_Y] = tan_y
        p[WIDTH] = width
        p[HEIGHT] = height
        p[LENS_RADIUS] = self.lens_radius
        p[FOCUS_DISTANCE] = self.focus_distance
        p[CORNER : CORNER + 3] = forward - tan_x * right + tan_y * up
        p[STEP_X : STEP_X + 3] = right * (2.0 * tan_x / width)
        p[STEP_Y : STEP_Y + 3] = -up * (2.0 * tan_y / height)
        return p


def camera_resolution(camera: np.ndarray) -> tuple[int, int]:
    """``(width, height)`` in pixels of a camera row (``SceneData.camera``)."""
    return int(camera[WIDTH]), int(camera[HEIGHT])


@device
def generate_ray(camera, fx, fy, ul1, ul2):
    """The camera ray through film point ``(fx, fy)`` and its two one-pixel neighbours.

    Parameters
    ----------
    camera : (CAMERA_PARAMS,) float64
        :meth:`PerspectiveCamera.params`.
    fx, fy : float
        Continuous film coordinates of the full image in pixels (x right, y down).
    ul1, ul2 : float
        Lens sample in [0, 1)^2 (ignored by a pinhole).

    Returns
    -------
    o, d, rx_o, rx_d, ry_o, ry_d : 3-tuples of float
        The ray (``d`` unit length) and the rays through ``(fx + 1, fy)`` and
        ``(fx, fy + 1)`` with the same lens point (``rx_o == ry_o == o``).
    """
    eye = (camera[EYE], camera[EYE + 1], camera[EYE + 2])
    corner = (camera[CORNER], camera[CORNER + 1], camera[CORNER + 2])
    step_x = (camera[STEP_X], camera[STEP_X + 1], camera[STEP_X + 2])
    step_y = (camera[STEP_Y], camera[STEP_Y + 1], camera[STEP_Y + 2])
    # Directions with unit forward component, so a point at depth z is eye + z * dc.
    dc = madd(madd(corner, step_x, fx), step_y, fy)
    dcx = add(dc, step_x)
    dcy = add(dc, step_y)
    lens_radius = camera[LENS_RADIUS]
    if lens_radius <= 0.0:
        return eye, normalize(dc), eye, normalize(dcx), eye, normalize(dcy)

    # ---- Thin lens: aim from the lens point at the film point's focus-plane point ----
    lx, ly = sample_uniform_disk_concentric(ul1, ul2)
    right = (camera[RIGHT], camera[RIGHT + 1], camera[RIGHT + 2])
    up = (camera[UP], camera[UP + 1], camera[UP + 2])
    o = madd(madd(eye, right, lens_radius * lx), up, lens_radius * ly)
    focus = camera[FOCUS_DISTANCE]
    d = normalize(sub(madd(eye, dc, focus), o))
    rx_d = normalize(sub(madd(eye, dcx, focus), o))
    ry_d = normalize(sub(madd(eye, dcy, focus), o))
    return o, d, o, rx_d, o, ry_d
