"""Accumulation of a still view: the running mean of the visibility of frames run with
``LSAOPass.run(..., frame=n)``, n = 0, 1, 2, ..., whose direction sets turn a further
golden-ratio step each frame, so the mean sees ever more directions and converges.

    acc = lsao_gl.Accumulation(ctx, size)
    ...
    v = ao.run(depth, projection, frame=acc.count)   # 0 after a reset: the camera moved
    shown = acc.add(v)                               # r32f, the mean of the frames so far
"""
from __future__ import annotations

import moderngl

from . import glstate
from .compute_pass import check_size, grid_groups
from .constants import IMAGE_UNITS
from .shaders import ShaderLibrary


class Accumulation:
    """A float texture of ``size`` holding the mean of the visibility textures added since the
    last :meth:`reset` (:attr:`count` of them). Owns its texture (and its programs unless
    ``shaders`` is given) and frees them in :meth:`release`; the app's bindings are kept."""

    def __init__(self, ctx: moderngl.Context, size, shaders: ShaderLibrary | None = None) -> None:
        self.ctx = ctx
        self.size = check_size(size)
        self._own_shaders = shaders is None
        self.shaders = shaders if shaders is not None else ShaderLibrary(ctx)
        self.mean = ctx.texture(self.size, 1, dtype="f4")
        """The mean visibility (r32f, rows in GL order): valid once :attr:`count` > 0."""
        self.mean.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.count = 0

    def reset(self) -> None:
        """Start again: the next :meth:`add` is the first frame (the view or a setting changed)."""
        self.count = 0

    def add(self, visibility: moderngl.Texture) -> moderngl.Texture:
        """Fold in one frame's visibility (an r32f texture of :attr:`size`, e.g. what
        ``LSAOPass.run`` returns); returns :attr:`mean`."""
        if self.mean is None:
            raise RuntimeError("Accumulation.add() after release()")
        if not isinstance(visibility, moderngl.Texture) or visibility.size != self.size or visibility.components != 1 \
                or visibility.dtype != "f4" or visibility.samples:
            raise ValueError(f"visibility must be an r32f texture of {self.size[0]}x{self.size[1]}")
        saved = glstate.snapshot()     # before the uniforms: setting them binds the program
        try:
            program = self.shaders.compute("core/accumulate.comp")
            self.count += 1
            program["u_size"].value = self.size
            program["u_weight"].value = 1.0 / self.count
            visibility.bind_to_image(IMAGE_UNITS["AUX"], read=True, write=False)
            self.mean.bind_to_image(IMAGE_UNITS["AUX2"], read=True, write=True)
            program.run(*grid_groups(self.size))
            self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT
                                    | moderngl.TEXTURE_UPDATE_BARRIER_BIT)
        finally:
            glstate.restore(saved)
        return self.mean

    def resize(self, size) -> None:
        """A new size (the window was resized): the mean starts again."""
        size = check_size(size)
        if size != self.size:
            self.mean.release()
            self.size = size
            self.mean = self.ctx.texture(size, 1, dtype="f4")
            self.mean.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.reset()

    def release(self) -> None:
        """Free the texture (and the programs this object compiled). Idempotent."""
        if self.mean is not None:
            self.mean.release()
            self.mean = None
        if self._own_shaders:
            self.shaders.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.release()
