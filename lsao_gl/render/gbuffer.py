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


SRGB8_ALPHA8 = 0x8C43   # GL_SRGB8_ALPHA8: base-colour images are sRGB-encoded; sampling decodes them
_ATTRIBUTES = (("in_position", 3), ("in_normal", 3), ("in_colour", 3), ("in_uv", 2))


class SceneBuffers:
    """A scene's vertex data on the GPU (one interleaved buffer: position, normal, colour, uv)
    and its base-colour textures (sRGB, mipmapped; a white texel for untextured triangles)."""

    def __init__(self, ctx: moderngl.Context, scene: Scene) -> None:
        self.scene = scene
        self.vbo = ctx.buffer(scene.interleaved())
        self._vaos: dict = {}
        self.textures = [self._texture(ctx, image) for image in scene.textures]
        self.white = self._texture(ctx, np.full((1, 1, 4), 255, np.uint8))

    @staticmethod
    def _texture(ctx, image: np.ndarray) -> moderngl.Texture:
        h, w = image.shape[:2]
        # image rows run top-down; GL's row 0 is the bottom, where uv v = 0 is
        texture = ctx.texture((w, h), 4, np.ascontiguousarray(image[::-1]).tobytes(), internal_format=SRGB8_ALPHA8)
        texture.build_mipmaps()
        texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        texture.anisotropy = 8.0
        return texture

    def vao(self, ctx, program) -> moderngl.VertexArray:
        key = id(program)
        if key not in self._vaos:
            fmt = " ".join(f"{size}f" if n in program else f"{4 * size}x" for n, size in _ATTRIBUTES)
            used = [n for n, _ in _ATTRIBUTES if n in program]
            self._vaos[key] = ctx.vertex_array(program, [(self.vbo, fmt, *used)])
        return self._vaos[key]

    def draw(self, ctx, program, unit: int = 0) -> None:
        """Draw every triangle with ``program``; a program that samples the base colour
        (``u_base_colour``, on texture ``unit``) gets each range's texture bound."""
        vao = self.vao(ctx, program)
        if "u_base_colour" not in program:
            vao.render(moderngl.TRIANGLES)
            return
        program["u_base_colour"].value = unit
        for first, count, texture in self.scene.texture_draws:
            (self.textures[texture] if texture >= 0 else self.white).use(unit)
            vao.render(moderngl.TRIANGLES, vertices=count, first=first)

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for texture in self.textures + [self.white]:
            texture.release()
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
            buffers.draw(ctx, program)
            ctx.disable(moderngl.DEPTH_TEST)
        self.drawn = ("depth", "view_depth") + (("normals",) if normals else ()) + (("albedo",) if albedo else ())

    def release(self) -> None:
        for fbo in self._fbos.values():
            fbo.release()
        for tex in self._textures:
            tex.release()
        if self._own_shaders:
            self.shaders.release()
