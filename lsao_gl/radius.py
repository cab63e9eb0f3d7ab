"""A radius to start from, proposed from the depth and the projection alone (what an app calling
the pass has), by the rule the renderer uses for a scene's objects."""
from __future__ import annotations

import moderngl
import numpy as np

from .compute_pass import check_window_depth
from .constants import RADIUS_FRACTION
from .projection import Projection

# The share of the visible points kept per view axis: their box is that of the central 90 %,
# so a few far pixels (a ground reaching the horizon, a stray distant object) do not set it.
EXTENT_QUANTILES = (0.05, 0.95)


def suggest_radius(depth, projection, *, linear_depth: bool = False) -> float:
    """An AO radius in view-space units (those of the app's view matrix) for this view:
    RADIUS_FRACTION (6 %) of the diagonal of the box that holds the visible surface in view
    space, the central 90 % of the visible texels' positions along each view axis
    (EXTENT_QUANTILES). The same fraction as ``Scene.default_radius``, which measures the
    framed objects' box instead (it knows the objects; from depth, a ground is part of the view).

    depth: the pass's depth input, a float (H, W) array (rows in GL order) or a single-sampled
        moderngl texture: window depth, or linear view depth with ``linear_depth=True``; sky
        as :meth:`lsao_gl.LSAOPass.run` reads it. projection: the 4x4 matrix that produced it.
    Raises ValueError when no texel holds a surface (nothing to measure), and for window depth
    with finite values outside [0, 1] (pass ``linear_depth=True`` for linear depth)."""
    if isinstance(depth, moderngl.Texture):
        if depth.samples or depth.components != 1 or depth.dtype not in ("f2", "f4") and not depth.depth:
            raise ValueError("suggest_radius reads a single-sampled depth or 1-channel float texture")
        dtype = np.float16 if depth.dtype == "f2" and not depth.depth else np.float32
        depth = np.frombuffer(depth.read(), dtype).reshape(depth.size[1], depth.size[0])
    depth = np.asarray(depth, np.float64)
    if depth.ndim != 2 or depth.size == 0:
        raise ValueError(f"depth must be an (H, W) array, got shape {depth.shape}")
    proj = Projection(projection)
    if not linear_depth:
        check_window_depth(depth)     # linear depth without its flag: name the flag, not "all sky"
    if linear_depth:
        with np.errstate(invalid="ignore"):
            z = np.where((depth > 0) & np.isfinite(depth), -depth, np.nan)
    else:
        z = proj.view_z(depth)
    ty, tx = np.nonzero(np.isfinite(z))
    if len(tx) == 0:
        raise ValueError("suggest_radius: the depth holds no surface (every texel is sky)")
    points = proj.view_position(tx, ty, z[ty, tx], (depth.shape[1], depth.shape[0]))
    lo, hi = np.quantile(points, EXTENT_QUANTILES, axis=0)
    return max(float(np.linalg.norm(hi - lo)) * RADIUS_FRACTION, 1e-6 * float(np.abs(points[:, 2]).max()))
