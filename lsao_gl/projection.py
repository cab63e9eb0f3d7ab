"""Projection matrices: validation, orientation (math vs GL memory order) and unprojection.

Convention: view space is right-handed with the camera looking down -z (OpenGL). The matrix is
in the *math* convention, ``clip = P @ [x, y, z, 1]`` (column vectors). Arrays in GL memory
order -- pyrr's ``Matrix44`` and ``matrix44.create_*`` results, GLM, what you ``.write()`` to a
uniform -- are the transpose; they are recognised by their layout and transposed.

Window depth follows ``glDepthRange(0, 1)`` with NDC z in [-1, 1]: ``d = (ndc_z + 1) / 2``.
Supported: perspective and orthographic, symmetric or off-centre, standard or reversed Z,
finite or infinite far plane.
"""
from __future__ import annotations

import numpy as np

from .constants import SKY_LIMIT

# Entries that must be zero for a perspective/orthographic projection (math convention).
_ZEROS = ((0, 1), (1, 0), (2, 0), (2, 1), (3, 0), (3, 1))


def _structured(m: np.ndarray) -> bool:
    return all(m[i, j] == 0.0 for i, j in _ZEROS) and m[0, 0] != 0.0 and m[1, 1] != 0.0


def _shows_depth_in_front(m: np.ndarray) -> bool:
    """Whether some view z < 0 (in front of the eye, w > 0) maps into NDC z's [-1, 1]. For a
    perspective ((a, b), (c, 0)) (z row, w row), c < 0: NDC z = a/c + b/(c z) sweeps from
    sign(b) * inf at the eye to a/c at infinity. An orthographic matrix always does."""
    if m[3, 2] == 0.0:
        return True
    if m[3, 2] > 0.0:
        return False
    ratio = m[2, 2] / m[3, 2]
    return ratio < 1.0 if m[2, 3] > 0.0 else ratio > -1.0 if m[2, 3] < 0.0 else False


def _canonical_w(m: np.ndarray) -> bool:
    return (m[3, 2] != 0.0 and m[3, 3] == 0.0) or (m[3, 2] == 0.0 and m[3, 3] != 0.0)


class Projection:
    """A validated projection. Attributes: ``matrix`` (float64, math convention),
    ``perspective``, ``reversed_z`` and ``far_depth`` (window depth of the far plane / sky)."""

    def __init__(self, matrix) -> None:
        if isinstance(matrix, Projection):
            matrix = matrix.matrix
        try:
            m = np.array(matrix, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"projection must be a 4x4 array of numbers, got {type(matrix).__name__}") from None
        if m.shape == (16,):
            m = m.reshape(4, 4)  # flat GL memory order, as written to a uniform
            m = m.T
        if m.shape != (4, 4):
            raise ValueError(f"projection must be 4x4, got shape {m.shape}")
        if not np.all(np.isfinite(m)):
            raise ValueError("projection has non-finite entries")
        if np.linalg.cond(m) > 1e12:
            raise ValueError("projection is not invertible")
        m = self._orient(m)
        if m[3, 2] > 0.0:
            raise ValueError("perspective projection must look down -z (OpenGL convention): m[3][2] > 0")
        self.matrix = m
        self.perspective = bool(m[3, 2] != 0.0)
        # Sign of d(ndc z)/d(view z) (times z^2 for perspective): positive when depth falls
        # with distance, i.e. reversed Z.
        slope = -m[2, 3] / m[3, 2] if self.perspective else m[2, 2] / m[3, 3]
        self.reversed_z = bool(slope > 0.0)
        self.far_depth = 0.0 if self.reversed_z else 1.0

    @staticmethod
    def _orient(m: np.ndarray) -> np.ndarray:
        """The math-order matrix of ``m`` or of its transpose (GL memory order). Only the
        lower right 2x2 block (z row, w row) can read both ways: the transpose of
        ((a, b), (c, 0)) is ((a, c), (b, 0)). Decided by what cannot be ambiguous first, that
        a perspective looks down -z (w = c z with c < 0: a reversed-Z matrix has b > 0, so its
        transpose looks down +z), then by the w row every library writes, (0, 0, -1, 0) or
        (0, 0, 0, 1); a matrix that still reads both ways is taken in math order."""
        candidates = [c for c in (m, m.T) if _structured(c) and _canonical_w(c)]
        if not candidates:
            raise ValueError(
                "projection is not a perspective or orthographic matrix (expected zeros at "
                "[0,1], [1,0], [2,0], [2,1], [3,0], [3,1] and a w row (0, 0, -1, 0) or (0, 0, 0, 1))")
        if len(candidates) == 2 and not np.array_equal(m, m.T):
            forward = [c for c in candidates if _shows_depth_in_front(c)]
            if len(forward) == 1:
                return forward[0].copy()

            # Both read as valid: prefer the one whose w row is (0, 0, +-1, 0) or (0, 0, 0, 1).
            def score(c):
                return abs(c[3, 2]) == 1.0 or (c[3, 2] == 0.0 and c[3, 3] == 1.0)
            if score(m.T) and not score(m):
                return m.T.copy()
        return candidates[0].copy()

    # --- numpy (float64) counterparts of glsl/core/view.glsl -------------------------------

    def uniforms(self) -> dict:
        m = self.matrix
        return {
            "u_proj_scale": (m[0, 0], m[1, 1]),
            "u_proj_shear": (m[0, 2], m[1, 2]),
            "u_proj_offset": (m[0, 3], m[1, 3]),
            "u_proj_z": (m[2, 2], m[2, 3]),
            "u_proj_w": (m[3, 2], m[3, 3]),
        }

    def view_z(self, window_depth: np.ndarray) -> np.ndarray:
        """View-space z of window depths; NaN where the texel is sky (far plane, out of
        range, non-finite, at infinity or behind the eye)."""
        m = self.matrix
        d = np.asarray(window_depth, dtype=np.float64)
        with np.errstate(all="ignore"):
            ndc = 2.0 * d - 1.0
            z = (m[2, 3] - ndc * m[3, 3]) / (ndc * m[3, 2] - m[2, 2])
            w = m[3, 2] * z + m[3, 3]
            sky = ~((d >= 0.0) & (d <= 1.0)) | (d == self.far_depth) | ~(np.abs(z) < SKY_LIMIT) | ~(w > 0.0)
        return np.where(sky, np.nan, z)

    def window_depth(self, view_z: np.ndarray) -> np.ndarray:
        """Window depth in [0, 1] of view-space z (inverse of :meth:`view_z`)."""
        m = self.matrix
        z = np.asarray(view_z, dtype=np.float64)
        with np.errstate(all="ignore"):
            ndc = (m[2, 2] * z + m[2, 3]) / (m[3, 2] * z + m[3, 3])
        return 0.5 * ndc + 0.5

    def view_position(self, tx, ty, z, input_size) -> np.ndarray:
        """View-space points (..., 3) of texel centres (tx + 0.5, ty + 0.5) at view z."""
        m = self.matrix
        w_in, h_in = input_size
        tx, ty, z = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (tx, ty, z)))
        ndc_x = 2.0 * (tx + 0.5) / w_in - 1.0
        ndc_y = 2.0 * (ty + 0.5) / h_in - 1.0
        w = m[3, 2] * z + m[3, 3]
        x = (ndc_x * w - m[0, 2] * z - m[0, 3]) / m[0, 0]
        y = (ndc_y * w - m[1, 2] * z - m[1, 3]) / m[1, 1]
        return np.stack([x, y, z], axis=-1)

    def reframed(self, kx: float, ky: float) -> "Projection":
        """The same frustum over an image whose NDC square spans ``kx`` x ``ky`` times this one's
        (its left and bottom edges kept): ndc' = (ndc + 1) / k - 1. The reduced-resolution pass's
        input, whose texels of n input texels each may reach past the input's far edges."""
        other = Projection.__new__(Projection)
        other.__dict__.update(self.__dict__)
        m = self.matrix.copy()
        for row, k in ((0, kx), (1, ky)):
            m[row] = m[row] / k + (1.0 / k - 1.0) * m[3]
        other.matrix = m
        return other


def with_guard_band(matrix, size, guard_band: int) -> np.ndarray:
    """The projection of a target ``guard_band`` texels larger on each side than ``size``
    (width, height), showing the same view in its centre: render the depth input with it."""
    m = Projection(matrix).matrix.copy()
    w, h = size
    m[0] *= w / (w + 2 * guard_band)
    m[1] *= h / (h + 2 * guard_band)
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float | None = None,
                reversed_z: bool = False) -> np.ndarray:
    """An OpenGL perspective matrix (math convention); ``far=None`` for an infinite far plane."""
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1], m[3, 2] = f / aspect, f, -1.0
    if far is None:
        m[2, 2], m[2, 3] = (1.0, 2.0 * near) if reversed_z else (-1.0, -2.0 * near)
    elif reversed_z:
        m[2, 2], m[2, 3] = (far + near) / (far - near), 2.0 * far * near / (far - near)
    else:
        m[2, 2], m[2, 3] = -(far + near) / (far - near), -2.0 * far * near / (far - near)
    return m


def orthographic(half_height: float, aspect: float, near: float, far: float,
                 reversed_z: bool = False) -> np.ndarray:
    """An OpenGL orthographic matrix (math convention) of a view volume 2*half_height tall."""
    m = np.eye(4)
    m[0, 0], m[1, 1] = 1.0 / (half_height * aspect), 1.0 / half_height
    s = 1.0 if reversed_z else -1.0
    m[2, 2], m[2, 3] = s * 2.0 / (far - near), s * (far + near) / (far - near)
    return m


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """World -> view matrix (math convention); a view along ``up`` picks x as its side."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s = s / np.linalg.norm(s) if np.linalg.norm(s) > 1e-9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m
