"""Leaving the app's GL state as it was."""
from __future__ import annotations

from contextlib import contextmanager

import moderngl

from .constants import IMAGE_UNITS, STORAGE_BINDINGS, TEXTURE_UNITS, UNIFORM_BLOCKS


def alive(obj) -> bool:
    """Whether a moderngl object exists and has not been released."""
    return obj is not None and type(getattr(obj, "mglo", None)).__name__ != "InvalidObject"


_alive = alive


@contextmanager
def kept_framebuffer(ctx: moderngl.Context):
    """Restore the bound framebuffer and viewport on exit. When none (or a released one) was
    bound, bind framebuffer 0, so that releasing ours never leaves moderngl pointing at a
    deleted framebuffer."""
    previous, viewport = ctx.fbo, ctx.viewport
    try:
        yield
    finally:
        if _alive(previous):
            previous.use()
        else:
            ctx.detect_framebuffer(0).use()
        ctx.viewport = viewport


# ---- raw GL bindings the compute passes touch ---------------------------------------------
# moderngl has no getters for these, so they are read and restored through the GL library
# itself (GLVND's libOpenGL dispatches to the current context).

import ctypes
import ctypes.util

_GL = None
CURRENT_PROGRAM, ACTIVE_TEXTURE, TEXTURE_BINDING_2D, SAMPLER_BINDING = 0x8B8D, 0x84E0, 0x8069, 0x8919
IMAGE_BINDING = (0x8F3A, 0x8F3B, 0x8F3C, 0x8F3D, 0x8F3E, 0x906E)   # name, level, layered, layer, access, format
SSBO_BINDING, SSBO_START, SSBO_SIZE = 0x90D3, 0x90D4, 0x90D5
UBO_BINDING, UBO_START, UBO_SIZE = 0x8A28, 0x8A29, 0x8A2A
TEXTURE0, TEXTURE_2D, SHADER_STORAGE_BUFFER, UNIFORM_BUFFER = 0x84C0, 0x0DE1, 0x90D2, 0x8A11
TEXTURE_INTERNAL_FORMAT, R16F, R32F = 0x1003, 0x822D, 0x822E
TEXTURE_2D_MULTISAMPLE, TEXTURE_BINDING_2D_MULTISAMPLE = 0x9100, 0x9104   # a multisampled depth input
# moderngl binds every buffer it creates, writes or reads on GL_ARRAY_BUFFER, and every texture
# it creates or reads on its default unit (the last one), which it also leaves active.
ARRAY_BUFFER, ARRAY_BUFFER_BINDING = 0x8892, 0x8894


def gl_library():
    """The GL entry points, or None where no GL library can be loaded (state then is not
    restored: documented)."""
    global _GL
    if _GL is None:
        for name in ("OpenGL", "GL"):
            path = ctypes.util.find_library(name)
            if path:
                try:
                    _GL = ctypes.CDLL(path)
                    break
                except OSError:
                    continue
        else:
            _GL = False
    return _GL or None


def _get(gl, pname) -> int:
    v = ctypes.c_int(0)
    gl.glGetIntegerv(pname, ctypes.byref(v))
    return v.value


def _get_i(gl, pname, index) -> int:
    v = ctypes.c_int(0)
    gl.glGetIntegeri_v(pname, index, ctypes.byref(v))
    return v.value


def _get_i64(gl, pname, index) -> int:
    v = ctypes.c_int64(0)
    gl.glGetInteger64i_v(pname, index, ctypes.byref(v))
    return v.value


def bound_texture_format(multisampled: bool = False) -> int | None:
    """The internal format of the 2-D (or 2-D multisample) texture bound on the active unit
    (moderngl cannot tell an external depth texture from a colour one), or None without a GL
    library."""
    gl = gl_library()
    if gl is None:
        return None
    v = ctypes.c_int(0)
    gl.glGetTexLevelParameteriv(TEXTURE_2D_MULTISAMPLE if multisampled else TEXTURE_2D, 0, TEXTURE_INTERNAL_FORMAT,
                                ctypes.byref(v))
    return v.value


@contextmanager
def kept_bindings(ctx: moderngl.Context):
    """Restore what moderngl's object creation, writes and reads change behind the app's back:
    the active texture unit, the 2-D (and multisample) texture on moderngl's default unit and
    the GL_ARRAY_BUFFER binding. Names deleted meanwhile come back as 0. A few glGet calls."""
    gl = gl_library()
    if gl is None:
        yield
        return
    unit = ctx.default_texture_unit
    active, array = _get(gl, ACTIVE_TEXTURE), _get(gl, ARRAY_BUFFER_BINDING)
    gl.glActiveTexture(TEXTURE0 + unit)
    textures = _get(gl, TEXTURE_BINDING_2D), _get(gl, TEXTURE_BINDING_2D_MULTISAMPLE)
    gl.glActiveTexture(active)
    try:
        yield
    finally:
        gl.glActiveTexture(TEXTURE0 + unit)
        for target, name in zip((TEXTURE_2D, TEXTURE_2D_MULTISAMPLE), textures):
            gl.glBindTexture(target, name if name and gl.glIsTexture(name) else 0)
        gl.glActiveTexture(active)
        gl.glBindBuffer(ARRAY_BUFFER, array if array and gl.glIsBuffer(array) else 0)


def snapshot(texture_units=tuple(TEXTURE_UNITS.values()), image_units=tuple(IMAGE_UNITS.values()),
             storage_bindings=tuple(STORAGE_BINDINGS.values()),
             uniform_blocks=tuple(UNIFORM_BLOCKS.values())) -> dict | None:
    """The bindings a pass is about to change (None without a GL library); by default the
    units and binding points of :mod:`lsao_gl.constants`, which every pass uses."""
    gl = gl_library()
    if gl is None:
        return None
    state = {"program": _get(gl, CURRENT_PROGRAM), "active": _get(gl, ACTIVE_TEXTURE),
             "array": _get(gl, ARRAY_BUFFER_BINDING), "units": {}, "images": {}, "buffers": {}, "blocks": {}}
    for unit in texture_units:
        gl.glActiveTexture(TEXTURE0 + unit)
        state["units"][unit] = (_get(gl, TEXTURE_BINDING_2D), _get(gl, SAMPLER_BINDING),
                                _get(gl, TEXTURE_BINDING_2D_MULTISAMPLE))
    gl.glActiveTexture(state["active"])
    for unit in image_units:
        state["images"][unit] = tuple(_get_i(gl, p, unit) for p in IMAGE_BINDING)
    for index in storage_bindings:
        state["buffers"][index] = (_get_i(gl, SSBO_BINDING, index), _get_i64(gl, SSBO_START, index),
                                   _get_i64(gl, SSBO_SIZE, index))
    for index in uniform_blocks:
        state["blocks"][index] = (_get_i(gl, UBO_BINDING, index), _get_i64(gl, UBO_START, index),
                                  _get_i64(gl, UBO_SIZE, index))
    return state


def restore(state: dict | None) -> None:
    """Rebind what :func:`snapshot` saw; names deleted since (an app's released object that
    stayed in a binding) are restored as 0, since GL refuses deleted names."""
    if state is None:
        return
    gl = gl_library()
    program = state["program"]
    gl.glUseProgram(program if program and gl.glIsProgram(program) else 0)
    for unit, (texture, sampler, multisampled) in state["units"].items():
        gl.glActiveTexture(TEXTURE0 + unit)
        gl.glBindTexture(TEXTURE_2D, texture if texture and gl.glIsTexture(texture) else 0)
        gl.glBindTexture(TEXTURE_2D_MULTISAMPLE, multisampled if multisampled and gl.glIsTexture(multisampled) else 0)
        gl.glBindSampler(unit, sampler if sampler and gl.glIsSampler(sampler) else 0)
    gl.glActiveTexture(state["active"])
    array = state.get("array", 0)
    gl.glBindBuffer(ARRAY_BUFFER, array if array and gl.glIsBuffer(array) else 0)
    for unit, (name, level, layered, layer, access, fmt) in state["images"].items():
        alive = bool(name) and bool(gl.glIsTexture(name))
        gl.glBindImageTexture(unit, name if alive else 0, level if alive else 0, layered if alive else 0,
                              layer if alive else 0, access, fmt)
    for target, table in ((SHADER_STORAGE_BUFFER, state["buffers"]), (UNIFORM_BUFFER, state["blocks"])):
        for index, (name, start, size) in table.items():
            alive = bool(name) and bool(gl.glIsBuffer(name))
            if alive and size:
                gl.glBindBufferRange(target, index, name, ctypes.c_ssize_t(start), ctypes.c_ssize_t(size))
            else:
                gl.glBindBufferBase(target, index, name if alive else 0)
