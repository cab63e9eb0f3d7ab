"""The float64 numpy twin of the reduced-resolution stages around the reduced pass
(lsao_gl.reduced): glsl/core/downsample.comp and glsl/core/upsample.comp, written from the
shaders' semantics, for small images: the independent check of those two shaders.

    low_z, low_normals, planes = downsample(view_z, normals, projection, n, depth_tolerance, guard_band)
    V = upsample(view_z, normals, planes, low_v, projection, n, guard, low_guard, low_output_size)

Conventions (those of lsao_gl.testing.numpy_twin):

- view space is right-handed, the camera at the origin looking down -z (OpenGL);
- images are numpy arrays (rows, columns) in GL row order: row 0 is the bottom row, element
  [y, x] is texel (x, y); texel centres are at (x + 0.5, y + 0.5);
- ``view_z`` is view-space z per *outer* input texel (guard band included, float64); sky is NaN
  (values whose magnitude reaches SKY_LIMIT, SKY_Z as the GPU stores it, are sky too);
- ``normals`` is None (the shaders' NORMALS 0: the paper's estimator) or (H, W, 3) the unit
  normal a per-pixel stage reads at each input texel (core/normals.glsl ``unit_normal``: the
  app's normals decoded and normalized, :func:`unit_normals`, or the buffer of normals from
  depth);
- reduced texel (i, j) covers the outer input texels [n i, n i + n) x [n j, n j + n) and lies at
  its block's centre (n (i + 1/2), n (j + 1/2)) in outer texel coordinates
  (:func:`block_centre_position`); its frame is ``projection.reframed(*ndc_scale(...))``.

Outputs: ``low_z`` (lh, lw), NaN for sky (the GPU stores SKY_Z); ``low_normals`` (lh, lw, 3)
((0, 0, 1) for sky) or None without normals; ``planes`` (lh, lw, 4), each reduced texel's
tangent plane (n, -n.q) as the upsample decodes it (glsl/core/planes.glsl: n quantized in 16-bit
octahedral coordinates, :func:`quantize_normal`, q on that plane) with the GPU's own sky plane
(0, 0, 0, SKY_Z) (a finite value that no point lies near); :func:`decode_planes` gives the
same of the GPU's.
"""
from __future__ import annotations

import numpy as np

from ..constants import (MERGE_NORMAL_HI, MERGE_NORMAL_LO, MERGE_PLANE_TOLERANCE, SKY_LIMIT, SKY_Z,
                         EDGE_MARGIN, UPSAMPLE_FALLBACK as FALLBACK, UPSAMPLE_REACH as REACH)
from ..projection import Projection
from ..reduced import reduced_layout

NORMAL_MAX = 32767     # core/planes.glsl: an octahedral code c is stored as c + NORMAL_MAX


def is_sky(z) -> np.ndarray:
    """core/view.glsl is_sky: NaN or a magnitude of at least SKY_LIMIT."""
    z = np.asarray(z, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return ~(z < SKY_LIMIT)


def unit_normals(values, unorm: bool = False) -> np.ndarray:
    """core/normals.glsl unit_normal of the app's normal texels (..., >= 3): 8-bit textures
    (``unorm``, the texel values as stored, 0..255 or 0..1) hold n * 0.5 + 0.5; 0 where the
    vector is zero."""
    v = np.asarray(values, dtype=np.float64)[..., :3]
    if unorm:
        if v.max(initial=0.0) > 1.0:
            v = v / 255.0
        v = v * 2.0 - 1.0
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(length > 0, v / np.where(length > 0, length, 1.0), 0.0)


def _m(projection) -> np.ndarray:
    return Projection(projection).matrix


def view_position(cx, cy, z, projection, input_size) -> np.ndarray:
    """core/view.glsl view_position: the view-space point (..., 3) at texel *coordinates*
    (cx, cy) (a texel's centre is its index + 0.5) and view z, over an input of ``input_size``."""
    m = _m(projection)
    w_in, h_in = input_size
    cx, cy, z = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (cx, cy, z)))
    w = m[3, 2] * z + m[3, 3]
    x = ((2.0 * cx / w_in - 1.0) * w - m[0, 2] * z - m[0, 3]) / m[0, 0]
    y = ((2.0 * cy / h_in - 1.0) * w - m[1, 2] * z - m[1, 3]) / m[1, 1]
    return np.stack([x, y, z], axis=-1)


def low_input_size(input_size, guard_band: int, n: int) -> tuple:
    """The reduced pass's input size (lsao_gl.reduced.reduced_layout) for an outer input of
    ``input_size`` (output plus ``guard_band`` on each side)."""
    size = tuple(v - 2 * guard_band for v in input_size)
    low_size, g = reduced_layout(size, guard_band, n)
    return tuple(v + 2 * g for v in low_size)


def ndc_scale(input_size, guard_band: int, n: int) -> tuple:
    """How much wider and taller the reduced input's NDC square is than the outer input's."""
    lw, lh = low_input_size(input_size, guard_band, n)
    return n * lw / input_size[0], n * lh / input_size[1]


def block_centre_position(i, j, z, projection, n: int, input_size) -> np.ndarray:
    """The view position of reduced texel (i, j)'s centre at view z, in the *outer* frame: the
    point of its block's centre (n (i + 1/2), n (j + 1/2)) in outer texel coordinates. The
    reduced pass's own frame (its projection reframed, texel centre (i + 1/2, j + 1/2) of the
    reduced input) must give the same point."""
    i, j = np.asarray(i, dtype=np.float64), np.asarray(j, dtype=np.float64)
    return view_position(n * (i + 0.5), n * (j + 0.5), z, projection, input_size)


def _sign_not_zero(v):
    return np.where(v >= 0.0, 1.0, -1.0)


def encode_normal(n) -> np.ndarray:
    """core/planes.glsl encode_normal: (..., 2) octahedral codes (0 .. 2 NORMAL_MAX) of unit
    normals (..., 3)."""
    n = np.asarray(n, dtype=np.float64)
    p = n[..., :2] / np.sum(np.abs(n), axis=-1, keepdims=True)
    p = np.where(n[..., 2:3] < 0.0, (1.0 - np.abs(p[..., ::-1])) * _sign_not_zero(p), p)
    return (np.round(np.clip(p, -1.0, 1.0) * NORMAL_MAX) + NORMAL_MAX).astype(np.int64)


def decode_normal(codes) -> np.ndarray:
    """core/planes.glsl decode_normal: the unit normals (..., 3) of octahedral codes (..., 2)."""
    p = (np.asarray(codes, dtype=np.float64) - NORMAL_MAX) / NORMAL_MAX
    n = np.concatenate([p, 1.0 - np.abs(p[..., :1]) - np.abs(p[..., 1:])], axis=-1)
    folded = (1.0 - np.abs(n[..., 1::-1])) * _sign_not_zero(n[..., :2])
    n[..., :2] = np.where(n[..., 2:3] < 0.0, folded, n[..., :2])
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def quantize_normal(n) -> np.ndarray:
    """The normal a plane texel stores (encode, then decode)."""
    return decode_normal(encode_normal(n))


def decode_planes(words, normals: bool) -> np.ndarray:
    """The planes (h, w, 4) the upsample decodes from the GPU's plane texels (h, w, 2) (uint32:
    the offset's float bits, the normal's codes); sky (offset SKY_Z) as (0, 0, 0, SKY_Z)."""
    words = np.asarray(words, dtype=np.uint32)
    offset = words[..., 0].view(np.float32).astype(np.float64)
    if normals:
        bits = words[..., 1].astype(np.int64)
        normal = decode_normal(np.stack([bits & 0xFFFF, bits >> 16], axis=-1))
    else:
        normal = np.broadcast_to([0.0, 0.0, 1.0], offset.shape + (3,))
    planes = np.concatenate([normal, offset[..., None]], axis=-1)
    return np.where((offset == np.float32(SKY_Z))[..., None], [0.0, 0.0, 0.0, SKY_Z], planes)


def _affine(z, perspective: bool):
    return 1.0 / z if perspective else z


def _blocks(image: np.ndarray, n: int, low_size, fill) -> np.ndarray:
    """(lh, lw, n * n, ...) of ``image`` (H, W, ...) padded with ``fill`` past its far edges;
    block index i = dy * n + dx (the shader's i % n, i / n: row-major, GL rows)."""
    lw, lh = low_size
    h, w = image.shape[:2]
    rest = image.shape[2:]
    pad = np.full((lh * n, lw * n) + rest, fill, dtype=np.float64)
    ch, cw = min(h, lh * n), min(w, lw * n)
    pad[:ch, :cw] = image[:ch, :cw]
    b = pad.reshape((lh, n, lw, n) + rest)
    b = np.moveaxis(b, 2, 1)           # (lh, lw, n(dy), n(dx), ...)
    return b.reshape((lh, lw, n * n) + rest)


def downsample(view_z, normals, projection, n: int, depth_tolerance: float, guard_band: int = 0):
    """glsl/core/downsample.comp: (low_z, low_normals, planes) of the reduced pass's input (see
    the module docstring). ``guard_band``: the outer pass's, in outer texels (it sets the
    reduced input's size through lsao_gl.reduced.reduced_layout)."""
    proj = Projection(projection)
    z_in = np.asarray(view_z, dtype=np.float64)
    z_in = np.where(is_sky(z_in), np.nan, z_in)
    ih, iw = z_in.shape
    lw, lh = low_input_size((iw, ih), guard_band, n)
    zs = _blocks(z_in, n, (lw, lh), np.nan)                 # (lh, lw, B); sky past the far edges
    sky = np.isnan(zs)
    nearest = np.argmax(np.where(sky, -np.inf, zs), axis=-1)   # first of the largest view z
    z = np.take_along_axis(zs, nearest[..., None], -1)[..., 0]
    block_sky = sky.all(axis=-1)
    z = np.where(block_sky, np.nan, z)
    with np.errstate(invalid="ignore", divide="ignore"):
        on = ~sky & (np.abs(1.0 - zs / z[..., None]) < depth_tolerance)
    ly, lx = np.mgrid[0:lh, 0:lw]
    far_side = ((lx + ly) & 1) == 1
    farthest = np.argmin(np.where(on, zs, np.inf), axis=-1)    # first of the smallest on-surface z
    chosen = np.where(far_side, farthest, nearest)
    z_chosen = np.take_along_axis(zs, chosen[..., None], -1)[..., 0]
    centre_x, centre_y = n * lx + 0.5 * n, n * ly + 0.5 * n
    if normals is None:
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.sum(np.where(on, _affine(zs, proj.perspective), 0.0), axis=-1) / (n * n)
            zc = np.where(on.sum(axis=-1) == n * n, _affine(mean, proj.perspective), z_chosen)
        planes = np.stack([np.zeros_like(zc), np.zeros_like(zc), np.ones_like(zc), -zc], axis=-1)
        low_normals = None
    else:
        nb = _blocks(np.asarray(normals, dtype=np.float64)[..., :3], n, (lw, lh), 0.0)
        bx = n * lx[..., None] + np.arange(n * n) % n
        by = n * ly[..., None] + np.arange(n * n) // n
        qi = view_position(bx + 0.5, by + 0.5, np.nan_to_num(zs), proj, (iw, ih))      # (lh, lw, B, 3)
        a = view_position(centre_x, centre_y, 0.0, proj, (iw, ih))
        b = view_position(centre_x, centre_y, 1.0, proj, (iw, ih)) - a

        def plane_at_centre(chosen):
            """downsample.comp plane_at_centre: (normal, zc, z_lo, z_hi, meets) per block."""
            z_chosen = np.take_along_axis(zs, chosen[..., None], -1)[..., 0]
            nv = np.take_along_axis(nb, chosen[..., None, None], 2)[:, :, 0]          # (lh, lw, 3)
            q = view_position(n * lx + chosen % n + 0.5, n * ly + chosen // n + 0.5, np.nan_to_num(z_chosen),
                              proj, (iw, ih))
            # the block's texels on the chosen texel's tangent plane bound the centre's depth
            on_plane = ~sky & (np.abs(np.sum((qi - q[..., None, :]) * nv[..., None, :], axis=-1))
                               <= MERGE_PLANE_TOLERANCE * np.linalg.norm(qi, axis=-1))
            z_lo = np.minimum(np.min(np.where(on_plane, zs, np.inf), axis=-1), z_chosen)
            z_hi = np.maximum(np.max(np.where(on_plane, zs, -np.inf), axis=-1), z_chosen)
            facing = np.sum(b * nv, axis=-1)
            with np.errstate(invalid="ignore", divide="ignore"):
                zc = np.where(np.abs(facing) > 1.0e-6, np.sum((q - a) * nv, axis=-1) / facing, np.inf)
                margin = 0.5 * (z_hi - z_lo) - EDGE_MARGIN * z_lo
                meets = (zc < 0.0) & (zc >= z_lo - margin) & (zc <= z_hi + margin)
            return nv, zc, z_lo, z_hi, meets

        near = plane_at_centre(nearest)
        far = plane_at_centre(chosen)
        # a far-side texel whose plane the centre's ray misses (an edge-on face): the nearest's
        keep_far = (chosen == nearest) | far[4]
        nv, zc, z_lo, z_hi, meets = (np.where(keep_far[..., None] if f.ndim == 3 else keep_far, f, g)
                                     for f, g in zip(far, near))
        covered = on.sum(axis=-1) == n * n      # (a covered block keeps its texel)
        beyond = ~covered & ~meets
        block_sky = block_sky | beyond
        zc = np.where(block_sky, 0.0, np.clip(zc, z_lo, z_hi))     # (sky blocks: replaced below)
        centre = view_position(centre_x, centre_y, zc, proj, (iw, ih))
        stored = quantize_normal(nv)
        planes = np.concatenate([stored, -np.sum(stored * centre, axis=-1, keepdims=True)], axis=-1)
        low_normals = np.where(block_sky[..., None], [0.0, 0.0, 1.0], nv)
    zc = np.where(block_sky, np.nan, zc)
    planes = np.where(block_sky[..., None], [0.0, 0.0, 0.0, SKY_Z], planes)
    return zc, low_normals, planes


def smoothstep(e0: float, e1: float, x):
    t = np.clip((np.asarray(x, dtype=np.float64) - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def mismatch(plane, p, n):
    """core/upsample.comp mismatch before the tolerance: (|plane . p|, 1 - cos) of a tap's
    tangent plane (..., 4) and a pixel's point p and normal n (None: no normals, the depth
    difference of the plane z = q.z and a cosine term of 0)."""
    if n is None:
        return np.abs(p[..., 2] + plane[..., 3]), np.zeros(p.shape[:-1])
    return (np.abs(np.sum(plane[..., :3] * p, axis=-1) + plane[..., 3]),
            1.0 - np.sum(plane[..., :3] * n, axis=-1))


def agreement(mx, my):
    """1 on the pixel's surface, falling to 0 off it (plane ramp times the normal ramp)."""
    return np.maximum(0.0, 1.0 - mx) * smoothstep(MERGE_NORMAL_LO, MERGE_NORMAL_HI, 1.0 - my)


def tap_weights(view_z, normals, planes, projection, n: int, guard: int, low_guard: int, low_output_size):
    """Per output pixel the upsample's 16 taps: (reduced input) indices (lx, ly), the tent weights
    (half-width REACH reduced texels) and the agreement and fallback terms, taps in the shader's
    order (dy, dx) for dy, dx in -1..2 from the pixel's base: the reduced texel at or left of
    (below) its centre, the lower left of its cell. For tests and :func:`upsample`."""
    proj = Projection(projection)
    z_in = np.asarray(view_z, dtype=np.float64)
    ih, iw = z_in.shape
    w, h = iw - 2 * guard, ih - 2 * guard
    py, px = np.mgrid[0:h, 0:w]
    tx, ty = px + guard, py + guard
    z = z_in[ty, tx]
    sky = is_sky(z)
    p = view_position(tx + 0.5, ty + 0.5, np.where(sky, -1.0, z), proj, (iw, ih))
    nv = None if normals is None else np.asarray(normals, dtype=np.float64)[ty, tx, :3]
    tolerance = MERGE_PLANE_TOLERANCE * np.linalg.norm(p, axis=-1)
    cx, cy = (tx + 0.5) / n - 0.5, (ty + 0.5) / n - 0.5
    bx, by = np.floor(cx).astype(int), np.floor(cy).astype(int)
    fx, fy = cx - bx, cy - by
    lo_x = lo_y = low_guard
    hi_x, hi_y = low_guard + low_output_size[0] - 1, low_guard + low_output_size[1] - 1
    taps = []
    for dy in range(1 - REACH, REACH + 1):
        for dx in range(1 - REACH, REACH + 1):
            lx = np.clip(bx + dx, lo_x, hi_x)
            ly = np.clip(by + dy, lo_y, hi_y)
            plane = np.asarray(planes, dtype=np.float64)[ly, lx]
            mx, my = mismatch(plane, p, nv)
            mx = mx / tolerance
            bil = np.maximum(0.0, 1.0 - np.abs(dx - fx) / REACH) * np.maximum(0.0, 1.0 - np.abs(dy - fy) / REACH)
            fallback = FALLBACK / (1.0 + mx + my / (1.0 - MERGE_NORMAL_HI))
            taps.append((lx, ly, bil, agreement(mx, my), fallback))
    return taps, sky


def upsample(view_z, normals, planes, low_v, projection, n: int, guard: int, low_guard: int,
             low_output_size) -> np.ndarray:
    """glsl/core/upsample.comp: V (h, w) of the output (the outer input minus ``guard`` on each
    side) from ``low_v``, the reduced pass's output (its output size ``low_output_size`` =
    (width, height), starting at reduced input texel ``low_guard``), and ``planes`` (the reduced
    input's, :func:`downsample`'s or the GPU's). Sky pixels are 1."""
    taps, sky = tap_weights(view_z, normals, planes, projection, n, guard, low_guard, low_output_size)
    low_v = np.asarray(low_v, dtype=np.float64)
    total = weight = 0.0
    for lx, ly, bil, agree, fallback in taps:
        wt = bil * (agree + fallback)
        total = total + wt * low_v[ly - low_guard, lx - low_guard]
        weight = weight + wt
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.where(weight > 0.0, total / np.where(weight > 0, weight, 1.0), 1.0)
    return np.where(sky, 1.0, v)


def bilinear_upsample(low_v, n: int, size, guard: int, low_guard: int) -> np.ndarray:
    """The naive upsample of the same reduced V: the upsample's bilinear weights and clamped
    taps with no surface test (what the edge-aware weights are there to beat), (h, w) of
    ``size`` = (w, h)."""
    low_v = np.asarray(low_v, dtype=np.float64)
    lh, lw = low_v.shape
    w, h = size
    py, px = np.mgrid[0:h, 0:w]
    cx, cy = (px + guard + 0.5) / n - 0.5 - low_guard, (py + guard + 0.5) / n - 0.5 - low_guard
    bx, by = np.floor(cx).astype(int), np.floor(cy).astype(int)
    fx, fy = cx - bx, cy - by
    out = 0.0
    for dy in (0, 1):
        for dx in (0, 1):
            vx, vy = np.clip(bx + dx, 0, lw - 1), np.clip(by + dy, 0, lh - 1)
            out = out + (fx if dx else 1.0 - fx) * (fy if dy else 1.0 - fy) * low_v[vy, vx]
    return out
