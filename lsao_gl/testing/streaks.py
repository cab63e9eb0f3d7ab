"""Grazing streaks: the fans of bright and dark rays a few sweep directions leave on a floor
seen at a low angle, measured where the truth is smooth.

A sphere resting on a floor is rotationally symmetric about the vertical through its contact
point, so the true obscurance of the floor is constant on every circle about that point. Seen
from in front at a low pitch, the screen-space quantity still varies only slowly along such
an arc (the depth buffer hides a little more of the sphere toward the arc's ends); the sweep's
directions, fixed on the screen, add ripples that fan out from the sphere across the floor.
:func:`streak_residual` samples V along arcs in front of the sphere (floor coordinates,
projected to the image) and returns the RMS of V about a smooth fit in the arc's angle (a
polynomial of degree :data:`FIT_DEGREE`): what no smooth variation explains.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..projection import Projection, perspective
from .analytic import AnalyticScene, Camera, Frame, Plane, Sphere, look_at
from .spokes import bilinear

ARC_RADII = (1.3, 4.0)      # floor distance from the contact point, in sphere radii
ARC_HALF_ANGLE = 70.0       # degrees either side of the direction toward the camera
FIT_DEGREE = 4
PITCHES = (6.0, 10.0, 20.0, 30.0)


AO_RADIUS = 4.0            # the radius R to run the pass with, in sphere radii (the courtyard's
                           # radius is of that order against its planters and balls)


class StreakScene(NamedTuple):
    frame: Frame
    pitch: float             # degrees above the floor
    sphere_radius: float     # view-space units
    view: np.ndarray         # 4x4 world -> view

    @property
    def radius(self) -> float:
        """The AO radius to measure with (view-space units)."""
        return AO_RADIUS * self.sphere_radius


def sphere_on_floor_at_pitch(pitch: float, size=(384, 216), sphere_radius: float = 0.25,
                             distance: float = 10.0, fov: float = 40.0) -> StreakScene:
    """A sphere of ``sphere_radius`` on the floor y = 0, its centre seen from ``distance``
    sphere radii at ``pitch`` degrees above the floor (camera in +z, looking toward -z) by a
    perspective camera of vertical field of view ``fov`` degrees. Images in GL row order."""
    r = sphere_radius
    a = np.radians(pitch)
    target = np.array([0.0, r, 0.0])
    eye = target + distance * r * np.array([0.0, np.sin(a), np.cos(a)])
    view = look_at(tuple(eye), tuple(target))
    w, h = size
    camera = Camera(view, perspective(fov, w / h, 0.2 * r, 400.0 * r))
    frame = AnalyticScene([Plane((0, 0, 0), (0, 1, 0)), Sphere((0, r, 0), r)]).render(camera, size)
    return StreakScene(frame, float(pitch), float(r), view)


class Streaks(NamedTuple):
    residual: float     # RMS of V about each arc's smooth fit, over all arcs
    worst_arc: float    # the largest per-arc RMS
    samples: int        # floor samples used (each with its 2x2 texels on the open floor)


def streak_residual(visibility: np.ndarray, scene: StreakScene, arcs: int = 12, samples: int = 256) -> Streaks:
    """Streaks of ``visibility`` (the pass's (H, W) output for ``scene``, GL row order) on
    ``arcs`` arcs from ARC_RADII[0] to ARC_RADII[1] sphere radii about the contact point,
    ``samples`` points each over +-ARC_HALF_ANGLE; points whose 2x2 bilinear texels are not
    all floor are left out."""
    v = np.asarray(visibility, np.float64)
    h, w = v.shape
    floor = scene.frame.object_id == 0
    proj = Projection(scene.frame.projection)
    phi = np.radians(np.linspace(-ARC_HALF_ANGLE, ARC_HALF_ANGLE, samples))
    residuals, count = [], 0
    for rho in np.linspace(*ARC_RADII, arcs) * scene.sphere_radius:
        world = np.stack([rho * np.sin(phi), np.zeros_like(phi), rho * np.cos(phi), np.ones_like(phi)], -1)
        clip = (world @ scene.view.T) @ proj.matrix.T
        ndc = clip[:, :2] / clip[:, 3:4]
        x = (ndc[:, 0] + 1) * 0.5 * w - 0.5      # texel-index coordinates
        y = (ndc[:, 1] + 1) * 0.5 * h - 0.5
        inside = (x >= 0) & (x < w - 1) & (y >= 0) & (y < h - 1)
        x0, y0 = np.floor(np.where(inside, x, 0)).astype(int), np.floor(np.where(inside, y, 0)).astype(int)
        open_floor = inside & floor[y0, x0] & floor[y0, x0 + 1] & floor[y0 + 1, x0] & floor[y0 + 1, x0 + 1]
        if open_floor.sum() <= 2 * (FIT_DEGREE + 1):
            continue
        values = bilinear(v, x[open_floor], y[open_floor])
        t = phi[open_floor]
        fit = np.polynomial.polynomial.polyval(t, np.polynomial.polynomial.polyfit(t, values, FIT_DEGREE))
        residuals.append(values - fit)
        count += int(open_floor.sum())
    if not residuals:
        raise ValueError("no arc of the floor in front of the sphere is visible in this view")
    all_res = np.concatenate(residuals)
    return Streaks(float(np.sqrt(np.mean(all_res ** 2))), float(max(np.sqrt(np.mean(r ** 2)) for r in residuals)),
                   count)
