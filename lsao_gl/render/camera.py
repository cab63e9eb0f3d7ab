"""An orbit/fly camera framed from scene bounds. Matrices are in the math convention
(``clip = projection @ view @ world``); world space is y up."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..projection import look_at, orthographic, perspective

FIT_MARGIN = 0.05      # of the half-width and half-height, left free around a fitted scene
FIT_POINTS = 200_000   # vertices a scene is fitted by at most (every n-th beyond)


@dataclass
class Camera:
    """Looks at ``target`` from ``distance`` along the direction given by ``yaw`` (about +y)
    and ``pitch`` (degrees). Orbit turns around the target; fly moves eye and target together."""

    target: np.ndarray
    distance: float
    yaw: float = 30.0
    pitch: float = 25.0
    fov_y: float = 50.0
    orthographic: bool = False
    scene_radius: float = 1.0
    bounds: np.ndarray | None = None

    @classmethod
    def framing(cls, bounds, yaw: float = 30.0, pitch: float = 25.0, fov_y: float = 50.0,
                orthographic: bool = False, depth_bounds=None) -> "Camera":
        """A camera that shows the whole box ``bounds`` = (min, max) (for a scene, its
        ``object_bounds``); the depth range covers ``depth_bounds`` (default ``bounds``; for a
        scene, all of it: ``scene.bounds``)."""
        lo, hi = np.asarray(bounds, np.float64)
        radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-6)
        distance = radius / math.sin(math.radians(fov_y) / 2.0) * 1.05
        clip = np.stack([lo, hi]) if depth_bounds is None else np.asarray(depth_bounds, np.float64)
        return cls((lo + hi) / 2.0, distance, yaw, pitch, fov_y, orthographic, radius, clip)

    @classmethod
    def fit(cls, points, aspect: float, yaw: float = 30.0, pitch: float = 25.0, fov_y: float = 50.0,
            orthographic: bool = False, depth_bounds=None, margin: float = FIT_MARGIN) -> "Camera":
        """A camera looking from ``yaw`` and ``pitch`` at ``points`` ((N, 3) world positions: a
        mesh's vertices, a box's corners), as close as it can be with every point inside an
        image of ``aspect`` (width / height), ``margin`` of the half-width and half-height left
        free (trimesh's ``look_at``: the points' box centred in the camera's frame). The depth
        range covers ``depth_bounds`` (default: the points' box)."""
        from trimesh.scene.cameras import look_at as trimesh_look_at

        points = np.asarray(points, np.float64).reshape(-1, 3)
        camera = cls.framing(np.stack([points.min(axis=0), points.max(axis=0)]), yaw, pitch, fov_y, orthographic,
                             depth_bounds)
        forward = camera.forward()
        right = np.cross(forward, (0.0, 1.0, 0.0))
        right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0.0, 0.0])
        rotation = np.eye(4)
        rotation[:3, :3] = np.column_stack([right, np.cross(right, forward), -forward])   # camera -> world
        tan_y = math.tan(math.radians(fov_y) / 2.0) * (1.0 - margin)
        tan = np.array([tan_y * aspect, tan_y])
        seen = points @ rotation[:3, :3]                       # in the camera's frame
        centre = rotation[:3, :3] @ ((seen.min(axis=0) + seen.max(axis=0)) / 2.0)
        if orthographic:
            # the half-height is distance * tan(fov_y / 2) (see projection()): no perspective term
            distance = float((np.abs(seen[:, :2] - (seen.min(axis=0) + seen.max(axis=0))[:2] / 2.0) / tan).max())
        else:
            eye = trimesh_look_at(points, np.degrees(2.0 * np.arctan(tan)), rotation=rotation)[:3, 3]
            distance = float(np.dot(eye - centre, -forward))
        camera.target, camera.distance = centre, max(distance, 1e-3 * camera.scene_radius)
        return camera

    @classmethod
    def for_scene(cls, scene, aspect: float, **kwargs) -> "Camera":
        """:meth:`fit` of a scene: the vertices within its objects' box (a large ground's far
        corners left out) filling the image, all of it within the depth range."""
        lo, hi = scene.object_bounds
        slack = 1e-6 * max(float(np.linalg.norm(hi - lo)), 1e-30)
        positions = np.asarray(scene.positions)
        inside = positions[np.all((positions >= lo - slack) & (positions <= hi + slack), axis=1)]
        step = max(1, len(inside) // FIT_POINTS)
        return cls.fit(inside[::step] if len(inside) else np.stack([lo, hi]), aspect, depth_bounds=scene.bounds,
                       **kwargs)

    def forward(self) -> np.ndarray:
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        return -np.array([math.cos(pitch) * math.sin(yaw), math.sin(pitch), math.cos(pitch) * math.cos(yaw)])

    @property
    def eye(self) -> np.ndarray:
        return np.asarray(self.target, np.float64) - self.forward() * self.distance

    def view(self) -> np.ndarray:
        return look_at(self.eye, self.eye + self.forward())

    def clip_range(self) -> tuple:
        """(near, far): tight around the scene bounds, for depth precision."""
        if self.bounds is None:
            far = self.distance + 3.0 * self.scene_radius
            return max(far * 1e-3, self.distance - 3.0 * self.scene_radius), far
        lo, hi = self.bounds
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        depth = (corners - self.eye) @ self.forward()
        far = max(float(depth.max()) * 1.01, 1e-3)
        # A ground far larger than the framed objects must not push the near plane past them.
        near = max(float(depth.min()) * 0.99, min(far * 1e-3, 0.1 * self.distance), 1e-4 * self.scene_radius)
        return near, far

    def projection(self, aspect: float) -> np.ndarray:
        near, far = self.clip_range()
        if self.orthographic:
            half = self.distance * math.tan(math.radians(self.fov_y) / 2.0)
            return orthographic(half, aspect, max(near, 1e-3), far)
        return perspective(self.fov_y, aspect, near, far)

    # ---- interaction (degrees, fractions of the view) ---------------------------------------

    def orbit(self, d_yaw: float, d_pitch: float) -> None:
        self.yaw = (self.yaw + d_yaw) % 360.0
        self.pitch = float(np.clip(self.pitch + d_pitch, -89.0, 89.0))

    def pan(self, dx: float, dy: float) -> None:
        """Move the target across the view by fractions of the visible height."""
        v = self.view()
        scale = 2.0 * self.distance * math.tan(math.radians(self.fov_y) / 2.0)
        self.target = np.asarray(self.target, np.float64) + (-dx * v[0, :3] - dy * v[1, :3]) * scale

    def zoom(self, factor: float) -> None:
        self.distance = float(np.clip(self.distance * factor, 1e-3 * self.scene_radius, 100.0 * self.scene_radius))

    def fly(self, forward: float, right: float, up: float) -> None:
        """Move eye and target together, in units of the scene radius."""
        v = self.view()
        step = (forward * self.forward() + right * v[0, :3] + up * np.array([0.0, 1.0, 0.0])) * self.scene_radius
        self.target = np.asarray(self.target, np.float64) + step
