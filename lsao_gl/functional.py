"""``ambient_obscurance``: the pass for numpy arrays, on a headless context of the calling thread."""
from __future__ import annotations

import threading
import weakref

import moderngl
import numpy as np

from .compute_pass import check_window_depth
from .context import check_context, create_context
from .lsao_pass import LSAOPass
from .projection import Projection
from .settings import make_settings

# A GL context is current in one thread only: each thread gets its own.
_per_thread = threading.local()


class _ThreadContext:
    """Holds a thread's default context; the context is released when the thread ends (its
    thread-local slot, the only reference, is cleared) or at interpreter exit."""

    def __init__(self) -> None:
        self.ctx = create_context()
        weakref.finalize(self, self.ctx.release)


def default_context() -> moderngl.Context:
    """The headless context that ``ambient_obscurance`` makes once per thread and reuses in that
    thread (worker threads each get their own; it is released when the thread ends)."""
    holder = getattr(_per_thread, "holder", None)
    if holder is None:
        holder = _per_thread.holder = _ThreadContext()
    return holder.ctx


def check_image(name: str, array, channels: int | None = None) -> np.ndarray:
    """A float32, C-contiguous (H, W) or (H, W, channels) copy of ``array``; clear errors."""
    if not isinstance(array, np.ndarray):
        raise TypeError(f"{name} must be a numpy array, got {type(array).__name__}")
    if array.dtype.kind != "f":
        raise TypeError(f"{name} must be a floating-point array, got dtype {array.dtype}")
    want = 2 if channels is None else 3
    if array.ndim != want or (channels is not None and array.shape[2] != channels):
        shape = "(H, W)" if channels is None else f"(H, W, {channels})"
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    if array.shape[0] < 1 or array.shape[1] < 1:
        raise ValueError(f"{name} is empty: shape {array.shape}")
    return np.ascontiguousarray(array, dtype=np.float32)


def ambient_obscurance(depth: np.ndarray, projection, *, normals: np.ndarray | None = None,
                       linear_depth: bool = False, ctx: moderngl.Context | None = None,
                       **settings) -> np.ndarray:
    """Visibility V in [0, 1] (float32, 1 = unoccluded) of a depth image.

    depth: float (H, W), rows in GL order (row 0 = bottom); window-space depth in [0, 1]
        (``glDepthRange(0, 1)``) or, with ``linear_depth=True``, the positive view distance
        along -z. Sky: the far-plane depth and non-finite values (and linear depth <= 0).
    projection: the 4x4 matrix that produced ``depth`` (see :mod:`lsao_gl.projection`).
    normals: optional float (H, W, 3) view-space unit normals.
    settings: any :class:`lsao_gl.Settings` field; ``guard_band`` texels on each side of the
        input receive nothing, so the result is (H - 2g, W - 2g).
    ctx: a moderngl context (4.3+) to run on; by default a headless one per thread (see
        :func:`default_context`).

    Window depth with finite values outside [0, 1] raises ValueError (it is not window depth:
    pass ``linear_depth=True`` for linear depth).
    """
    depth = check_image("depth", depth)
    if not linear_depth:
        check_window_depth(depth)
    if normals is not None:
        normals = check_image("normals", normals, 3)
        if normals.shape[:2] != depth.shape:
            raise ValueError(f"normals {normals.shape[:2]} and depth {depth.shape} differ in size")
    projection = Projection(projection)
    s = make_settings(**settings)
    h, w = depth.shape
    g = s.guard_band
    if h - 2 * g < 1 or w - 2 * g < 1:
        raise ValueError(f"guard_band {g} leaves nothing of a {w}x{h} depth image")
    ctx = ctx or default_context()
    check_context(ctx)
    # The pass compiles into a library of its own and releases it with itself: a library cached
    # per context would hold programs of whatever context was current when it compiled them.
    with LSAOPass(ctx, (w - 2 * g, h - 2 * g), settings=s) as ao:
        depth_tex = ctx.texture((w, h), 1, depth.tobytes(), dtype="f4")
        normal_tex = None if normals is None else ctx.texture((w, h), 3, normals.tobytes(), dtype="f4")
        ao._window_depth_checked = True       # checked above, on the array itself
        try:
            ao.run(depth_tex, projection, normal_tex, linear_depth=linear_depth)
            return ao.read()
        finally:
            depth_tex.release()
            if normal_tex is not None:
                normal_tex.release()
