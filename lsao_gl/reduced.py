"""The reduced-resolution path (``Settings.resolution`` < 1): depth in at the output resolution,
the sweep, the gather and the reconstruction at 1 / n of it per axis, V out at the output size.

Stages around a pass of the reduced size (the same pass class, its own line layout):

- ``downsample`` (glsl/core/downsample.comp): each n x n block of the input's view z becomes
  one texel of the reduced pass's input, in a checkerboard the block's nearest and its farthest
  surface, with that texel's normal (the app's, or those reconstructed from the full-resolution
  depth), at the block's centre on that texel's tangent plane, and that plane for the upsample
  (glsl/core/planes.glsl, 8 bytes);
- the reduced pass's own stages (its sweep, gather and reconstruction), on a projection whose
  NDC covers its texels (:meth:`lsao_gl.projection.Projection.reframed`);
- ``upsample`` (glsl/core/upsample.comp): each output pixel takes the reduced V of the taps
  on its own surface (its tangent plane and normal), so nothing leaks across a silhouette or
  a crease.

The guard band stays a count of output texels: the reduced pass gets ``guard_band // n`` of
its own. Its output covers every reduced texel that holds an output pixel.
"""
from __future__ import annotations

import math
from typing import Callable

import moderngl

from .compute_pass import blocks_over, grid_groups
from .constants import IMAGE_UNITS, STORAGE_BINDINGS, UNIFORM_BLOCKS, UPSAMPLE_BLOCKS
from .settings import Settings
from .uniform_block import FRAME


def reduced_settings(settings: Settings, guard_band: int) -> Settings:
    """The settings of the pass at the reduced size: what the upsample and the stages after it
    (strength, multi-bounce) do is left to the full-resolution pass."""
    return settings.replace(resolution=1.0, guard_band=guard_band, strength=1.0, multi_bounce=False)


def reduced_layout(size, guard_band: int, n: int) -> tuple:
    """(output size, guard band) of the reduced pass for an output of ``size`` with ``guard_band``:
    reduced texel i holds input texels [n i, n i + n), and the output starts at input texel g."""
    g = guard_band // n
    return tuple(math.ceil((guard_band + v) / n) - g for v in size), g


class ReducedResolution:
    """A pass of the reduced size and the stages around it, for a full-resolution pass
    ``outer`` (its input size, view z, normals, Frame block and output). ``make_inner(size,
    guard_band)`` builds the reduced pass (any :class:`~lsao_gl.compute_pass.ComputePass`:
    LSAO's own, or a peer for a comparison at the same resolution); ``normals``: whether it
    reads normals (the downsample then gives it the chosen texels' normals as a texture)."""

    def __init__(self, outer, n: int, make_inner: Callable, normals: bool) -> None:
        self.outer = outer
        self.n = n
        size, guard = reduced_layout(outer.size, outer.guard_band, n)
        self.inner = make_inner(size, guard)
        self.inner.feed_view_z()     # the downsample writes it
        iw, ih = outer.input_size
        lw, lh = self.inner.input_size
        self.ndc_scale = (n * lw / iw, n * lh / ih)
        """How much wider and taller the reduced input's NDC square is (it may reach past the input)."""
        self._low_normals = outer.ctx.texture((lw, lh), 4, dtype="f4") if normals else None
        self._low_planes = outer.ctx.texture((lw, lh), 2, dtype="u4")

    def release(self) -> None:
        self.inner.release()
        for name in ("_low_normals", "_low_planes"):
            if getattr(self, name) is not None:
                getattr(self, name).release()
                setattr(self, name, None)

    def allocated_bytes(self) -> dict:
        sizes = {f"reduced {k}": v for k, v in self.inner.allocated_bytes().items()}
        for name, texture in (("normals", self._low_normals), ("planes", self._low_planes)):
            if texture is not None:
                sizes[f"reduced {name}"] = texture.components * 4 * texture.width * texture.height
        return sizes

    def compute(self, source: int, normals, projection) -> None:
        """Downsample, the reduced pass's stages, upsample into ``outer.visibility``. ``source``:
        the outer pass's normal source (0 none, 1 the app's texture ``normals``, 2 its buffer of
        normals from depth, bound); its view z and Frame block are bound."""
        outer, inner, ctx = self.outer, self.inner, self.outer.ctx
        shaders = outer.shaders
        normal_switch = dict(REDUCTION=self.n, NORMALS=source)
        inner._view_z.bind_to_image(IMAGE_UNITS["AUX"], read=False, write=True)
        self._low_planes.bind_to_image(IMAGE_UNITS["AUX2"], read=False, write=True)
        if self._low_normals is not None:
            self._low_normals.bind_to_image(IMAGE_UNITS["AUX3"], read=False, write=True)
        down = shaders.compute("core/downsample.comp", **normal_switch, **outer._view_z_defines())
        if source == 1:
            outer._bind_normals(down, normals)
        outer._set(down, {"u_low_input_size": inner.input_size})
        outer._stage("downsample", down, grid_groups(inner.input_size))
        ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT
                           | moderngl.TEXTURE_FETCH_BARRIER_BIT)

        inner.profile = outer.profile
        if hasattr(inner, "count_work"):
            inner.count_work = outer.count_work
        inner.timings, inner.dispatches = {}, {}
        self.projection = projection.reframed(*self.ndc_scale)   # the reduced stages' frame
        inner._frame_block.write(FRAME.pack(inner.frame_values(self.projection)))
        inner._frame_block.bind_to_uniform_block(UNIFORM_BLOCKS["FRAME"])
        inner._view_z.bind_to_image(IMAGE_UNITS["VIEW_Z"], read=True, write=False)
        inner._compute(self._low_normals)
        for table, values in ((outer.timings, inner.timings), (outer.dispatches, inner.dispatches)):
            for name, value in values.items():
                table[name] = table.get(name, 0) + value

        outer._frame_block.bind_to_uniform_block(UNIFORM_BLOCKS["FRAME"])
        if outer._view_z is not None:
            outer._view_z.bind_to_image(IMAGE_UNITS["VIEW_Z"], read=True, write=False)
        self._low_planes.bind_to_image(IMAGE_UNITS["AUX2"], read=True, write=False)
        block = UPSAMPLE_BLOCKS[self.n]
        up = shaders.compute("core/upsample.comp", BLOCK_X=block[0], BLOCK_Y=block[1], **normal_switch,
                             **outer._view_z_defines())
        if source == 1:
            outer._bind_normals(up, normals)
        elif source == 2:
            outer._normals_from_depth.bind_to_storage_buffer(STORAGE_BINDINGS["NORMALS"])
        ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT)
        inner.visibility.bind_to_image(IMAGE_UNITS["AUX"], read=True, write=False)
        outer._bind_output()
        first, cells = self.upsample_cells()
        outer._set(up, {"u_low_output_size": inner.size, "u_low_guard": inner.guard_band,
                        "u_first_cell": first, "u_cells": cells})
        outer._stage("upsample", up, grid_groups(blocks_over(cells, block)))

    def upsample_cells(self) -> tuple:
        """(first, count) of the upsample's cells per axis: cell b holds the output pixels whose
        centre lies between reduced texel centres b and b + 1 (reduced input texels)."""
        n, g = self.n, self.outer.guard_band
        cell = lambda t: math.floor((t + 0.5) / n - 0.5)
        first = tuple(cell(g) for _ in range(2))
        return first, tuple(cell(g + v - 1) - f + 1 for v, f in zip(self.outer.size, first))
