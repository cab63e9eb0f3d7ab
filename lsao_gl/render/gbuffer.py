"""The deferred G-buffer stage: a scene's triangles -> depth, view-space normals, albedo.

Rendered ``guard_band`` texels larger on each side than the output with a widened
projection (:func:`lsao_gl.with_guard_band`), so that the AO pass sees occluders just off
screen. Only the targets a frame needs are drawn: depth always, normals and albedo on request.
"""
from __future__ import annotations

import moderngl
import numpy as np

from ..glstate import kept_framebuffer
from ..projection import with_guard_band
from .mesh import Scene
from ..shaders import ShaderLibrary


class SceneBuffers:
    """A scene's vertex data on the GPU (one interleaved buffer: position, normal, colour)."""

    def __init__(self, ctx: moderngl.Context, scene: Scene) -> None:
        self.scene = scene
        self.vbo = ctx.buffer(scene.interleaved())
        self._vaos: dict = {}

    def vao(self, ctx, program) -> moderngl.VertexArray:
        key = id(program)
        if key not in self._vaos:
            names = ("in_position", "in_normal", "in_colour")
            fmt = " ".join("3f" if n in program else "12x" for n in names)
            self._vaos[key] = ctx.vertex_array(program, [(self.vbo, fmt, *[n for n in names if n in program])])
        return self._vaos[key]

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        self.vbo.release()


class GBuffer:
    """Targets of ``size`` + 2 * ``guard_band``: ``depth`` (DEPTH_COMPONENT24, window depth,
    for the depth test), ``view_depth`` (R32F linear view depth, 0 = sky: what the AO pass
    reads), ``normals`` (RGBA16F view-space unit normals), ``albedo`` (RGBA8)."""

    def __init__(self, ctx: moderngl.Context, size, guard_band: int = 0, shaders: ShaderLibrary | None = None) -> None:
        self.ctx = ctx
        self.size = tuple(size)
        self.guard_band = guard_band
        self._own_shaders = shaders is None
        self.shaders = shaders if shaders is not None else ShaderLibrary(ctx)
        g = guard_band
        self.input_size = (self.size[0] + 2 * g, self.size[1] + 2 * g)
        self.depth = ctx.depth_texture(self.input_size)
        self.view_depth = ctx.texture(self.input_size, 1, dtype="f4")
        self.normals = ctx.texture(self.input_size, 4, dtype="f2")
        self.albedo = ctx.texture(self.input_size, 4, dtype="f1")
        self._textures = (self.depth, self.view_depth, self.normals, self.albedo)
        for tex in self._textures[1:]:
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._fbos = {
            (False, False): ctx.framebuffer([self.view_depth], self.depth),
            (True, False): ctx.framebuffer([self.view_depth, self.normals], self.depth),
            (True, True): ctx.framebuffer([self.view_depth, self.normals, self.albedo], self.depth),
        }
        self.drawn: tuple = ()
        """Which targets the last :meth:`render` drew, e.g. ``("depth", "normals")``."""

    def projection(self, projection) -> np.ndarray:
        """The widened projection that the targets are rendered with."""
        return with_guard_band(projection, self.size, self.guard_band)

    def render(self, buffers: SceneBuffers, view, projection, *, normals: bool = True, albedo: bool = True) -> None:
        """Draw ``buffers`` seen through ``view`` and the output's ``projection`` (both math
        convention). Albedo implies normals (they share one framebuffer)."""
        normals = normals or albedo
        fbo = self._fbos[(normals, albedo)]
        program = self.shaders.program("render/gbuffer.vert", "render/gbuffer.frag", WRITE_NORMALS=int(normals),
                                       WRITE_ALBEDO=int(albedo))
        program["u_view"].write(np.asarray(view, np.float32).T.tobytes())
        program["u_projection"].write(np.asarray(self.projection(projection), np.float32).T.tobytes())
        ctx = self.ctx
        with kept_framebuffer(ctx):
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.disable(moderngl.CULL_FACE)
            buffers.vao(ctx, program).render(moderngl.TRIANGLES)
            ctx.disable(moderngl.DEPTH_TEST)
        self.drawn = ("depth", "view_depth") + (("normals",) if normals else ()) + (("albedo",) if albedo else ())

    def release(self) -> None:
        for fbo in self._fbos.values():
            fbo.release()
        for tex in self._textures:
            tex.release()
        if self._own_shaders:
            self.shaders.release()
