"""Headless OpenGL 4.3+ core contexts: EGL first, OSMesa as the fallback."""
from __future__ import annotations

import ctypes
import ctypes.util

import moderngl

REQUIRED_VERSION = 430
BACKENDS = ("egl", "osmesa")


class ContextError(RuntimeError):
    """No usable OpenGL context: says which backends were tried and why each failed."""


def create_context(backend: str | None = None, require: int = REQUIRED_VERSION) -> moderngl.Context:
    """A standalone (windowless) moderngl context of at least OpenGL ``require`` (430 = 4.3).

    ``backend=None`` tries EGL, then OSMesa; ``"egl"`` or ``"osmesa"`` forces one.
    """
    if backend is not None and backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS} or None, got {backend!r}")
    failures = []
    for name in (backend,) if backend else BACKENDS:
        try:
            ctx = _egl(require) if name == "egl" else _osmesa(require)
        except Exception as exc:  # each backend fails in its own way; report them all
            failures.append(f"{name}: {exc}")
            continue
        check_context(ctx, require)
        return ctx
    raise ContextError("no OpenGL %d.%d core context could be created (%s). Install Mesa's EGL "
                       "(Debian: libegl1 libegl-mesa0 libgl1-mesa-dri) or OSMesa (libosmesa6)."
                       % (require // 100, require % 100 // 10, "; ".join(failures)))


def check_context(ctx, require: int = REQUIRED_VERSION) -> None:
    """Raise if ``ctx`` is not a moderngl context of at least version ``require``."""
    if not isinstance(ctx, moderngl.Context):
        raise TypeError(f"ctx must be a moderngl.Context, got {type(ctx).__name__}")
    if ctx.version_code < require:
        raise ValueError(f"lsao_gl needs OpenGL {require // 100}.{require % 100 // 10} (compute shaders); "
                         f"this context is {ctx.version_code // 100}.{ctx.version_code % 100 // 10} "
                         f"({ctx.info.get('GL_RENDERER', '?')})")


def _egl(require: int) -> moderngl.Context:
    return moderngl.create_standalone_context(backend="egl", require=require)


class _OSMesaLoader:
    """moderngl's loader protocol (load_opengl_function, release) over libOSMesa."""

    _FORMAT, _PROFILE, _CORE, _MAJOR, _MINOR, _RGBA = 0x22, 0x33, 0x34, 0x36, 0x37, 0x1908

    def __init__(self, require: int) -> None:
        path = ctypes.util.find_library("OSMesa")
        if path is None:
            raise OSError("libOSMesa not found")
        lib = ctypes.CDLL(path)
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        lib.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_int]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
        major, minor = require // 100, require % 100 // 10
        attrs = (ctypes.c_int * 9)(self._FORMAT, self._RGBA, self._PROFILE, self._CORE,
                                   self._MAJOR, major, self._MINOR, minor, 0)
        handle = lib.OSMesaCreateContextAttribs(attrs, None)
        if not handle:
            raise OSError("OSMesaCreateContextAttribs failed (no %d.%d core profile?)" % (major, minor))
        self._buffer = (ctypes.c_ubyte * 16)()   # a 2x2 RGBA colour buffer; we render to FBOs
        if not lib.OSMesaMakeCurrent(handle, self._buffer, 0x1401, 2, 2):
            lib.OSMesaDestroyContext(handle)
            raise OSError("OSMesaMakeCurrent failed")
        self._lib, self._handle = lib, handle

    def load_opengl_function(self, name: str) -> int:
        return self._lib.OSMesaGetProcAddress(name.encode()) or 0

    def release(self) -> None:
        if self._handle:
            self._lib.OSMesaDestroyContext(self._handle)
            self._handle = None


def _osmesa(require: int) -> moderngl.Context:
    loader = _OSMesaLoader(require)
    return moderngl.create_context(context=loader, require=require)
