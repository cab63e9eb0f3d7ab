"""The LSAO pass: depth in -> linearize -> sweep -> gather -> visibility texture out."""
from __future__ import annotations

import moderngl

from . import layout
from .compute_pass import ComputePass
from .settings import Settings, make_settings
from .shaders import ShaderLibrary


class LSAOPass(ComputePass):
    """Line-Sweep Ambient Obscurance over an app's depth buffer.

    ``LSAOPass(ctx, size, **settings)`` allocates everything for an output of ``size`` =
    (width, height) pixels; the depth input must be ``size + 2 * guard_band`` on each axis.
    ``run(depth, projection, normals=None)`` returns :attr:`visibility`, an ``r32f`` texture
    of ``size`` holding V in [0, 1] (1 = unoccluded, sky = 1), rows in GL order.

    run's inputs:
        depth: the app's depth texture (``ctx.depth_texture``: window-space depth), or a
            1-channel float texture of window depth (``linear_depth=False``) or of linear view
            depth, the positive distance along -z (``linear_depth=True``, the default for
            non-depth textures). Size: output size plus the guard band on each side.
            Far-plane depth, out-of-range and non-finite values are sky.
        projection: 4x4, the matrix that produced ``depth`` (covering the guard band); see
            :mod:`lsao_gl.projection` for the convention (pyrr's works as is).
        normals: optional view-space unit normals, same size as ``depth``, 3 or 4 channels;
            float textures hold n, 8-bit textures hold n * 0.5 + 0.5.

    The pass owns its textures, buffers, sampler and programs and frees them in
    :meth:`release` (or at the end of a ``with`` block); it never releases the app's objects.
    It binds its own sampler over the texture units it reads and clears it afterwards, so the
    app's textures keep their own sampling state.
    """

    def __init__(self, ctx: moderngl.Context, size, *, settings: Settings | None = None,
                 shaders: ShaderLibrary | None = None, **overrides) -> None:
        self.settings = make_settings(settings, **overrides)
        super().__init__(ctx, size, self.settings.guard_band, shaders)

    def _build(self) -> None:
        s = self.settings
        w, h = self.size
        self.orientations = layout.orientations(s.directions, s.line_spacing, s.sample_spacing, self.input_size,
                                                s.guard_band)
        self.total_lines = layout.total_lines(self.orientations)
        width = 8 if s.estimator == "cosine" else 4     # (occlusion, measure) or obscurance alone
        self._records = self.ctx.buffer(reserve=width * len(self.orientations) * w * h)
        self._orient_buffer = self.ctx.buffer(layout.pack(self.orientations))
        self._objects += [self._records, self._orient_buffer]
        self._normals_from_depth = None      # allocated on the first run that needs it

    def update(self, **overrides) -> None:
        """Change settings; size-dependent resources are rebuilt only when needed."""
        new = self.settings.replace(**overrides)
        layout_keys = ("directions", "line_spacing", "sample_spacing", "guard_band", "estimator")
        rebuild = any(getattr(new, k) != getattr(self.settings, k) for k in layout_keys)
        self.settings = new
        self.guard_band = new.guard_band
        if rebuild:
            self._reallocate()

    def uniforms(self, projection) -> dict:
        s = self.settings
        return dict(super().uniforms(projection), u_radius=s.radius, u_orientation_count=len(self.orientations),
                    u_sample_spacing=s.sample_spacing, u_sample_phase=s.guard_band % s.sample_spacing,
                    u_total_lines=self.total_lines,
                    u_depth_tolerance=s.depth_tolerance)

    def _defines(self) -> dict:
        return dict(FALLOFF_QUADRATIC=int(self.settings.falloff == "quadratic"),
                    ESTIMATOR=("paper", "horizon", "cosine").index(self.settings.estimator))

    def _normal_source(self, normals) -> int:
        """0: none (the paper's estimator), 1: the app's texture, 2: reconstructed from depth."""
        if self.settings.estimator == "paper":
            return 0
        return 1 if normals is not None else 2

    def _compute(self, values: dict, normals) -> None:
        s = self.settings
        source = self._normal_source(normals)
        if source == 2:
            if self._normals_from_depth is None:
                self._normals_from_depth = self.ctx.buffer(reserve=16 * self.input_size[0] * self.input_size[1])
                self._objects.append(self._normals_from_depth)
            rebuild = self.shaders.compute("normals.comp")
            self._set(rebuild, values)
            self._normals_from_depth.bind_to_storage_buffer(3)
            iw, ih = self.input_size
            self._stage("normals", rebuild, ((iw + 7) // 8, (ih + 7) // 8))
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        sweep = self.shaders.compute("sweep.comp", NORMALS=source, STACK_CAPACITY=s.stack_capacity,
                                     OCCLUDERS=int(s.occluders == "stack"), **self._defines())
        self._set(sweep, values)
        if source == 1:
            self._bind_normals(sweep, normals)
        self._records.bind_to_storage_buffer(0)
        self._orient_buffer.bind_to_storage_buffer(1)
        self._stage("sweep", sweep, ((self.total_lines + 63) // 64,))
        self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        gather = self.shaders.compute("gather.comp", **self._defines())
        self._set(gather, values)
        self.visibility.bind_to_image(0, read=False, write=True)
        self._stage("gather", gather, self._tile_groups())

    def run_memory_floor(self, projection) -> None:
        """Benchmark kernel: the sweep's reads and writes without its stack logic. Reads the
        view z of the previous :meth:`run`."""
        from .projection import Projection
        program = self.shaders.compute("memory_floor.comp", ESTIMATOR=0)
        self._set(program, self.uniforms(Projection(projection)))
        self._view_z.bind_to_storage_buffer(2)
        self._records.bind_to_storage_buffer(0)
        self._orient_buffer.bind_to_storage_buffer(1)
        self._stage("memory_floor", program, ((self.total_lines + 63) // 64,))
