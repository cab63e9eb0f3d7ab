"""Peers as their authors ship them, on the same inputs as LSAO (linear depth, the G-buffer's
view-space normals, the projection), every stage timed:

- :class:`XeGTAOPass` -- Intel's XeGTAO 1.30 (GameTechDev/XeGTAO): its quality presets, its
  default (ray-tracer-tuned) constants, Hilbert-curve R2 noise, the 5-MIP depth prefilter and
  one edge-aware denoise pass (its default "sharp" level). Its own target is cosine-weighted
  binary visibility within the radius. Its data flow as shipped: the prefilter gathers and
  linearizes the raw depth (no separate linearize stage), the main pass gathers its edge
  depths, the denoise takes two pixels per invocation from gathers.
- :class:`HBAOPlusPass` -- NVIDIA HBAO+ (GFSDK_SSAO.h defaults): 8 directions x 4 steps within
  the radius, N.V bias 0.1, power 2, deinterleaved 4x4 jitter, cross-bilateral blur (radius 4,
  sharpness 16).

Our GLSL, written from the published sources' description of the algorithms (see
docs/accuracy.md for what differs: float working textures where the originals store 8 bits,
exact acos where XeGTAO uses a polynomial, one full-resolution pass where HBAO+ renders 16
quarter-resolution layers).
"""
from __future__ import annotations

import math

import moderngl
import numpy as np

from ..compute_pass import ComputePass, blocks_over, grid_groups
from ..constants import IMAGE_UNITS, TEXTURE_UNITS
from ..projection import Projection
from ..reduced import ReducedResolution
from ..shaders import ShaderLibrary

# XeGTAO's quality levels: (slices, steps per side)
XEGTAO_PRESETS = {"low": (1, 2), "medium": (2, 2), "high": (3, 3), "ultra": (9, 3)}
XEGTAO_MIPS = 5


def _radius(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < math.inf:
        raise ValueError(f"radius must be a positive finite number, got {value!r}")
    return float(value)


class _PeerPass(ComputePass):
    """A peer needs the app's normals and a perspective projection (neither peer supports
    orthographic cameras as shipped)."""

    def __init__(self, ctx, size, *, radius: float, guard_band: int, shaders: ShaderLibrary | None) -> None:
        self.radius = _radius(radius)
        self.depth_tolerance = 0.1
        super().__init__(ctx, size, guard_band, shaders)

    def _check_extra(self, normals) -> None:
        if normals is None:
            raise ValueError(f"{type(self).__name__} needs view-space normals")

    def run(self, depth, projection, normals=None, *, linear_depth=None):
        if not Projection(projection).perspective:
            raise ValueError(f"{type(self).__name__} supports perspective projections only (as its authors ship it)")
        return super().run(depth, projection, normals, linear_depth=linear_depth)


class XeGTAOPass(_PeerPass):
    """XeGTAO at ``quality`` (``low``, ``medium``, ``high`` -- its default -- or ``ultra``);
    ``radius`` is XeGTAO's effect radius (view units). Stages: prefilter, main, denoise."""

    def __init__(self, ctx: moderngl.Context, size, *, quality: str = "high", radius: float = 1.0,
                 guard_band: int = 0, shaders: ShaderLibrary | None = None) -> None:
        if quality not in XEGTAO_PRESETS:
            raise ValueError(f"quality must be one of {sorted(XEGTAO_PRESETS)}, got {quality!r}")
        self.quality = quality
        super().__init__(ctx, size, radius=radius, guard_band=guard_band, shaders=shaders)

    def _build(self) -> None:
        ctx = self.ctx
        self._mips = ctx.texture(self.input_size, 1, dtype="f4")
        self._mips.build_mipmaps(0, XEGTAO_MIPS - 1)          # allocates the chain the prefilter fills
        self._mip_sampler = ctx.sampler(filter=(moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST),
                                        compare_func="", repeat_x=False, repeat_y=False,
                                        min_lod=0.0, max_lod=float(XEGTAO_MIPS - 1))
        self._term = ctx.texture(self.size, 1, dtype="f4")     # working AO term (8-bit values)
        self._edges = ctx.texture(self.size, 1, dtype="f4")    # packed edges (8-bit values)
        self._objects += [self._mips, self._mip_sampler, self._term, self._edges]

    def _mipmapped(self, texture) -> bool:
        return texture is self._mips

    def _linearizes(self) -> bool:
        return False      # as shipped: the prefilter reads the raw depth (a 2 x 2 gather) and linearizes it

    def _compute(self, normals) -> None:
        iw, ih = self.input_size
        prefilter = self.shaders.compute("bench/xegtao_prefilter.comp", **self._view_z_defines())
        for level, unit in enumerate(("OUTPUT", "AUX", "AUX2", "AUX3", "AUX4")):
            self._mips.bind_to_image(IMAGE_UNITS[unit], read=False, write=True, level=level)
        self._stage("prefilter", prefilter, ((iw + 15) // 16, (ih + 15) // 16))
        self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)

        slices, steps = XEGTAO_PRESETS[self.quality]
        main = self.shaders.compute("bench/xegtao_main.comp", SLICES=slices, STEPS=steps)
        self._bind_normals(main, normals)
        self._mip_sampler.use(TEXTURE_UNITS["AUX"])
        self._mips.use(TEXTURE_UNITS["AUX"])
        self._term.bind_to_image(IMAGE_UNITS["OUTPUT"], read=False, write=True)
        self._edges.bind_to_image(IMAGE_UNITS["AUX"], read=False, write=True)
        try:
            self._stage("main", main, self._pixel_groups())
        finally:
            self._mip_sampler.clear(TEXTURE_UNITS["AUX"])
        self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)

        denoise = self.shaders.compute("bench/xegtao_denoise.comp")
        for unit, texture in (("AUX", self._term), ("AUX2", self._edges)):
            self.sampler.use(TEXTURE_UNITS[unit])
            texture.use(TEXTURE_UNITS[unit])
        self._bind_output()
        try:
            # two horizontal pixels per invocation, as shipped
            self._stage("denoise", denoise, grid_groups(blocks_over(self.size, (2, 1))))
        finally:
            self.sampler.clear(TEXTURE_UNITS["AUX"])
            self.sampler.clear(TEXTURE_UNITS["AUX2"])


class ReducedPeer(_PeerPass):
    """A peer as shipped (``peer``, its arguments ``peer_args``) run at ``resolution`` of the
    output per axis between LSAO's own downsample and upsample (lsao_gl.reduced): what the
    peer would give at LSAO's reduced presets' resolution, every stage timed."""

    def __init__(self, ctx: moderngl.Context, size, *, peer=None, resolution: float = 0.5, radius: float = 1.0,
                 guard_band: int = 0, shaders: ShaderLibrary | None = None, **peer_args) -> None:
        self._peer, self._peer_args = peer or XeGTAOPass, peer_args
        self._n = round(1.0 / resolution)
        super().__init__(ctx, size, radius=radius, guard_band=guard_band, shaders=shaders)

    def _build(self) -> None:
        self.reduced = ReducedResolution(
            self, self._n, lambda size, guard: self._peer(self.ctx, size, radius=self.radius, guard_band=guard,
                                                          shaders=self.shaders, **self._peer_args), normals=True)
        self._objects.append(self.reduced)

    def allocated_bytes(self) -> dict:
        return {**super().allocated_bytes(), **self.reduced.allocated_bytes()}

    def _linearizes(self) -> bool:
        return False

    def _compute(self, normals) -> None:
        self.reduced.compute(1, normals, self._projection)


class HBAOPlusPass(_PeerPass):
    """HBAO+ with NVIDIA's defaults; ``steps`` 4 (default) or 8 (its STEP_COUNT_8), ``blur``
    on by default. ``seed`` draws the 16 jitters of the deinterleaved layers.
    Stages: ao, blur_x, blur_y."""

    def __init__(self, ctx: moderngl.Context, size, *, radius: float = 1.0, bias: float = 0.1,
                 power: float = 2.0, steps: int = 4, blur: bool = True, blur_radius: int = 4,
                 sharpness: float = 16.0, seed: int = 0, guard_band: int = 0,
                 shaders: ShaderLibrary | None = None) -> None:
        if steps not in (4, 8):
            raise ValueError(f"steps must be 4 or 8 (HBAO+'s step counts), got {steps!r}")
        if blur_radius not in (2, 4):
            raise ValueError(f"blur_radius must be 2 or 4 (HBAO+'s blur radii), got {blur_radius!r}")
        if not 0.0 <= bias < 1.0:
            raise ValueError(f"bias must be in [0, 1), got {bias!r}")
        self.bias, self.power, self.steps = float(bias), float(power), int(steps)
        self.blur, self.blur_radius, self.sharpness = bool(blur), int(blur_radius), float(sharpness)
        rng = np.random.default_rng(seed)
        angle = 2.0 * np.pi * rng.random(16) / 8.0     # a rotation within one direction's sector
        self.jitter = np.stack([np.cos(angle), np.sin(angle), rng.random(16), np.zeros(16)], 1).astype("f4")
        super().__init__(ctx, size, radius=radius, guard_band=guard_band, shaders=shaders)

    def _build(self) -> None:
        if self.blur:     # without the blur the AO pass writes the visibility itself
            self._ao = self.ctx.texture(self.size, 2, dtype="f4")       # (AO, view depth)
            self._ao_x = self.ctx.texture(self.size, 2, dtype="f4")     # after the x blur
            self._objects += [self._ao, self._ao_x]

    def _compute(self, normals) -> None:
        main = self.shaders.compute("bench/hbao_plus.comp", STEPS=self.steps, BLUR=int(self.blur))
        self._set(main, {"u_bias": self.bias, "u_power": self.power})
        main["u_jitter"].write(self.jitter.tobytes())
        self._bind_normals(main, normals)
        if self.blur:
            self._ao.bind_to_image(IMAGE_UNITS["OUTPUT"], read=False, write=True)
        else:
            self._bind_output()
        self._stage("ao", main, self._pixel_groups())
        if not self.blur:
            return
        for axis, source, final in (((1, 0), self._ao, False), ((0, 1), self._ao_x, True)):
            self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)
            blur = self.shaders.compute("bench/hbao_plus_blur.comp", BLUR_RADIUS=self.blur_radius, FINAL=int(final))
            self._set(blur, {"u_axis": axis, "u_sharpness": self.sharpness})
            self.sampler.use(TEXTURE_UNITS["AUX"])
            source.use(TEXTURE_UNITS["AUX"])
            if final:
                self._bind_output()
            else:
                self._ao_x.bind_to_image(IMAGE_UNITS["OUTPUT"], read=False, write=True)
            try:
                self._stage("blur_y" if final else "blur_x", blur, self._pixel_groups())
            finally:
                self.sampler.clear(TEXTURE_UNITS["AUX"])
