"""``ambient_obscurance``: the pass for numpy arrays, on a headless context of the calling thread."""
from __future__ import annotations

import atexit
import ctypes
import ctypes.util
import threading
import weakref
from contextlib import contextmanager
from typing import NamedTuple

import moderngl
import numpy as np

from .compute_pass import check_input_size, check_window_depth
from .context import check_context, create_context
from .lsao_pass import LSAOPass
from .projection import Projection
from .settings import make_settings

# A GL context is current in one thread at a time. Threads borrow headless EGL contexts from one
# small pool instead of making their own: a context made and released per thread leaves
# megabytes behind in the driver (a thread pool that keeps making threads grew without bound).
_per_thread = threading.local()


class _EGL:
    """The few EGL entry points the pool needs: which context is current, and making none or
    another current (the one glcontext's EGL backend uses; GLVND's libEGL)."""

    def __init__(self) -> None:
        path = ctypes.util.find_library("EGL")
        if path is None:
            raise OSError("libEGL not found")
        lib = ctypes.CDLL(path)
        for name in ("eglGetCurrentDisplay", "eglGetCurrentContext", "eglGetCurrentSurface"):
            getattr(lib, name).restype = ctypes.c_void_p
        lib.eglGetCurrentSurface.argtypes = [ctypes.c_int]
        lib.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
        lib.eglMakeCurrent.restype = ctypes.c_uint
        self.lib = lib

    def current(self) -> tuple:
        """(display, draw surface, read surface, context) current in the calling thread."""
        lib = self.lib
        return (lib.eglGetCurrentDisplay(), lib.eglGetCurrentSurface(0x3059), lib.eglGetCurrentSurface(0x305A),
                lib.eglGetCurrentContext())

    def make_current(self, state: tuple) -> bool:
        return bool(self.lib.eglMakeCurrent(*state))


class _Pooled(NamedTuple):
    ctx: moderngl.Context
    display: int      # its EGL display and context handles
    handle: int


class ContextPool:
    """Headless EGL contexts that threads borrow and give back (one thread at a time each), so
    that threads come and go without making contexts: at most ``keep`` idle ones are kept,
    more are released when given back. Where EGL is missing (the OSMesa fallback) each
    thread makes its own, as before (``available`` is False)."""

    def __init__(self, keep: int = 8) -> None:
        self.keep = keep
        self.created = 0
        """How many contexts the pool has made (a test of reuse)."""
        self._idle: list = []
        self._lock = threading.Lock()
        try:
            self._egl = _EGL()
        except OSError:
            self._egl = None
        atexit.register(self.clear)

    @property
    def available(self) -> bool:
        return self._egl is not None

    def take(self) -> _Pooled:
        """A context made current in the calling thread (an idle one, else a new one)."""
        with self._lock:
            entry = self._idle.pop() if self._idle else None
        if entry is None:
            ctx = create_context("egl")
            with self._lock:
                self.created += 1
        else:
            ctx = entry.ctx
            ctx.__enter__()      # glcontext: eglMakeCurrent of its surfaceless context
        display, _, _, handle = self._egl.current()
        return _Pooled(ctx, display, handle)

    def give(self, entry: _Pooled) -> None:
        """Give back a context current in the calling thread: made current nowhere, then idle
        (or released beyond ``keep``)."""
        if len(self._idle) >= self.keep:
            entry.ctx.release()
        self._egl.make_current((entry.display, None, None, None))
        if type(entry.ctx.mglo).__name__ != "InvalidObject":
            with self._lock:
                self._idle.append(entry)

    @contextmanager
    def borrowed(self):
        """A context current in the calling thread for the block; what was current before (an
        app's own context, or none) is current again after it."""
        before = self._egl.current()
        entry = self.take()
        try:
            yield entry.ctx
        finally:
            self.give(entry)
            if before[3]:
                self._egl.make_current(before)

    def clear(self) -> None:
        """Release the idle contexts (at interpreter exit)."""
        with self._lock:
            idle, self._idle = self._idle, []
        for entry in idle:
            entry.ctx.release()


CONTEXTS = ContextPool()


class _ThreadContext:
    """Holds a thread's default context; when the thread ends (its thread-local slot, the only
    reference, is cleared in that thread) the context goes back to the pool, or is released
    where it cannot (no EGL, or the slot is cleared elsewhere)."""

    def __init__(self) -> None:
        if CONTEXTS.available:
            entry = CONTEXTS.take()
            self.ctx = entry.ctx
            weakref.finalize(self, _thread_ended, entry)
        else:
            self.ctx = create_context()
            weakref.finalize(self, self.ctx.release)


def _thread_ended(entry: _Pooled) -> None:
    if CONTEXTS._egl.current()[3] == entry.handle:
        CONTEXTS.give(entry)
    else:
        entry.ctx.release()


def default_context() -> moderngl.Context:
    """The headless context that this thread uses, current in it: borrowed from the process's
    pool on the first call and kept until the thread ends, then given back for another thread
    (worker threads each hold their own while they run)."""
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
    ctx: a moderngl context (4.3+) to run on; by default the thread's :func:`default_context`
        when it has one, else a headless context borrowed from the process's pool for this call
        (what was current in the thread before is current again after it).

    Window depth with finite values outside [0, 1] raises ValueError (it is not window depth:
    pass ``linear_depth=True`` for linear depth). ``multi_bounce`` and ``specular_occlusion``
    need inputs this function does not take (an albedo, a roughness): use :class:`LSAOPass`.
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
    for name, needs in (("multi_bounce", "albedo=texture"), ("specular_occlusion", "roughness=")):
        if getattr(s, name):
            raise ValueError(f"ambient_obscurance returns V alone: {name} needs LSAOPass(ctx, size, {name}=True)"
                             f".run(..., {needs}) and the pass's {name} texture")
    h, w = depth.shape
    g = s.guard_band
    if h - 2 * g < 1 or w - 2 * g < 1:
        raise ValueError(f"guard_band {g} leaves nothing of a {w}x{h} depth image")
    check_input_size((w - 2 * g, h - 2 * g), g)    # the pass's own words, before any GL work
    if ctx is not None:
        check_context(ctx)
        return _run(ctx, depth, projection, normals, linear_depth, s)
    if getattr(_per_thread, "holder", None) is None and CONTEXTS.available:
        with CONTEXTS.borrowed() as borrowed:
            return _run(borrowed, depth, projection, normals, linear_depth, s)
    return _run(default_context(), depth, projection, normals, linear_depth, s)


def _run(ctx: moderngl.Context, depth: np.ndarray, projection: Projection, normals: np.ndarray | None,
         linear_depth: bool, s) -> np.ndarray:
    h, w = depth.shape
    g = s.guard_band
    # The pass compiles into a library of its own and releases it with itself: a library cached
    # per context would hold programs of whatever context was current when it compiled them.
    with LSAOPass(ctx, (w - 2 * g, h - 2 * g), settings=s) as ao:
        depth_tex = ctx.texture((w, h), 1, depth.tobytes(), dtype="f4")
        normal_tex = None if normals is None else ctx.texture((w, h), 3, normals.tobytes(), dtype="f4")
        ao._depth_range_checked(depth_tex, mark=True)      # checked by the caller, on the array itself
        try:
            ao.run(depth_tex, projection, normal_tex, linear_depth=linear_depth)
            return ao.read()
        finally:
            depth_tex.release()
            if normal_tex is not None:
                normal_tex.release()
