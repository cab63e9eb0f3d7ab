"""Specks: single pixels far darker (or lighter) than the surface around them, measured as
isolated minima of an image.

A pixel is a speck when its value is more than ``margin`` below the second darkest of its 8
adjacent pixels that the depth continues to (relative view-depth difference below
``depth_tolerance``). A crease or a contact line is no speck: each of its pixels has two
neighbours along it about as dark; a speck has at most one (so does a dark line's last pixel,
which counts too). Pixels on the image's border are not judged.

Judged on visibility alone (:func:`dark_specks` of V) this also counts faces one pixel wide
that are truly darker than their surroundings: a riser or a rim's side seen edge-on (the
ray-traced truth of the courtyard seen from above has 36 such pixels at 960x540). Against a
reference, :func:`error_specks` counts only what the method adds: pixels far darker than the
truth where their neighbours are not (dots that are not there) and far lighter (thin dark faces
erased).
"""
from __future__ import annotations

import numpy as np


def dark_specks(visibility: np.ndarray, view_depth: np.ndarray, margin: float = 0.1,
                depth_tolerance: float = 0.1) -> np.ndarray:
    """Boolean mask (the shape of ``visibility``) of dark specks. ``view_depth``: positive
    distance along -z per output pixel, NaN or non-positive for sky."""
    v = np.asarray(visibility, np.float64)
    z = np.asarray(view_depth, np.float64)
    z = np.where(np.isfinite(z) & (z > 0), z, np.nan)
    h, w = v.shape
    pv = np.pad(v, 1, constant_values=np.nan)
    pz = np.pad(z, 1, constant_values=np.nan)
    neighbours = []
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dx or dy:
                qv, qz = pv[1 + dy:1 + dy + h, 1 + dx:1 + dx + w], pz[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
                with np.errstate(invalid="ignore"):
                    continues = np.abs(1.0 - qz / z) < depth_tolerance
                neighbours.append(np.where(continues, qv, np.inf))
    second_darkest = np.sort(np.stack(neighbours), axis=0)[1]
    specks = ~np.isnan(z) & np.isfinite(second_darkest) & (v < second_darkest - margin)
    specks[[0, -1], :] = specks[:, [0, -1]] = False
    return specks


def error_specks(visibility: np.ndarray, reference: np.ndarray, view_depth: np.ndarray, margin: float = 0.2,
                 depth_tolerance: float = 0.1) -> tuple:
    """(too_dark, too_light) boolean masks: the specks of the error ``visibility - reference``
    and of its negative (see the module docstring)."""
    error = np.asarray(visibility, np.float64) - np.asarray(reference, np.float64)
    return (dark_specks(error, view_depth, margin, depth_tolerance),
            dark_specks(-error, view_depth, margin, depth_tolerance))
