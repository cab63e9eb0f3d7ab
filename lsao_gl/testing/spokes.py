"""Star spokes: the K-fold wedges a fixed set of K sweep directions leaves around every object,
measured where the truth has no angular structure at all.

A sphere resting on a floor, seen from straight above, gives a rotationally symmetric depth
buffer: the true obscurance is constant on every circle about the contact point. Any angular
harmonic of V on such a circle is an artifact; those at K and 2K are the spokes of K
directions. :func:`spoke_amplitude` is their strength: the RMS over circles from 1.1 to 2.6
silhouette radii of sqrt(a_K^2 + a_2K^2), a_m the amplitude (half the peak-to-peak) of
harmonic m.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..projection import perspective
from .analytic import AnalyticScene, Camera, Frame, Plane, Sphere, look_at

RING_RADII = (1.1, 2.6)    # in silhouette radii: where the spokes are plain and the floor open


class SpokeScene(NamedTuple):
    frame: Frame
    centre: tuple           # (x, y) pixel coordinates of the contact point (texel-index space)
    silhouette: float       # the sphere's silhouette radius in pixels


def sphere_on_floor(size: int = 256, silhouette: float = 32.0, sphere_radius: float = 0.25,
                    height: float = 2.0) -> SpokeScene:
    """A sphere of ``sphere_radius`` (view-space units; the pass's default radius is 1) on the
    floor y = 0, seen from ``height`` straight above its centre by a perspective camera whose
    field of view makes the silhouette ``silhouette`` pixels in radius in a ``size``-square
    image."""
    r = sphere_radius
    half_angle = np.arcsin(r / (height - r))
    fov = 2.0 * np.degrees(np.arctan(np.tan(half_angle) * (size / 2) / silhouette))
    camera = Camera(look_at((0.0, height, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0)),
                    perspective(fov, 1.0, 0.05 * height, 20.0 * height))
    frame = AnalyticScene([Plane((0, 0, 0), (0, 1, 0)), Sphere((0, r, 0), r)]).render(camera, (size, size))
    return SpokeScene(frame, (size / 2 - 0.5, size / 2 - 0.5), float(np.sqrt(np.sum(frame.object_id == 1) / np.pi)))


def bilinear(image: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``image`` (H, W) sampled at texel-index coordinates (x, y), bilinearly (inside only)."""
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    return (image[y0, x0] * (1 - fx) * (1 - fy) + image[y0, x0 + 1] * fx * (1 - fy)
            + image[y0 + 1, x0] * (1 - fx) * fy + image[y0 + 1, x0 + 1] * fx * fy)


class Spokes(NamedTuple):
    amplitude: float        # RMS over the rings of sqrt(a_K^2 + a_2K^2)
    harmonic_k: float       # RMS over the rings of a_K
    harmonic_2k: float      # RMS over the rings of a_2K
    worst_harmonic: float   # the largest a_m over m = 1..4K on any ring (what else remains)
    obscurance: float       # mean 1 - V over the rings (what the spokes modulate)


def spoke_amplitude(visibility: np.ndarray, scene: SpokeScene, directions: int, rings: int = 16,
                    samples: int = 1024) -> Spokes:
    """Angular harmonics of ``visibility`` (the pass's output for ``scene``) on ``rings``
    circles from RING_RADII[0] to RING_RADII[1] silhouette radii about the contact point,
    ``samples`` bilinear samples each."""
    theta = np.arange(samples) * (2.0 * np.pi / samples)
    cx, cy = scene.centre
    a_k, a_2k, worst, mean = [], [], 0.0, []
    for radius in np.linspace(*RING_RADII, rings) * scene.silhouette:
        ring = bilinear(np.asarray(visibility, np.float64), cx + radius * np.cos(theta), cy + radius * np.sin(theta))
        amplitude = 2.0 * np.abs(np.fft.rfft(ring) / samples)
        a_k.append(amplitude[directions])
        a_2k.append(amplitude[2 * directions])
        worst = max(worst, float(amplitude[1:4 * directions + 1].max()))
        mean.append(1.0 - ring.mean())
    a_k, a_2k = np.array(a_k), np.array(a_2k)
    return Spokes(float(np.sqrt(np.mean(a_k ** 2 + a_2k ** 2))), float(np.sqrt(np.mean(a_k ** 2))),
                  float(np.sqrt(np.mean(a_2k ** 2))), worst, float(np.mean(mean)))
