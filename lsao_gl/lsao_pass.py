"""The LSAO pass: depth in -> linearize -> (normals from depth) -> sweep ->
gather -> (reconstruct, with interleaved direction sets) -> AO out (-> lighting: multi-bounce
and specular occlusion, only when asked)."""
from __future__ import annotations

import dataclasses
import math
import operator
from typing import NamedTuple

import moderngl
import numpy as np

from . import glstate, layout, segments
from .compute_pass import ComputePass, blocks_over, check_input_size, grid_groups
from .reduced import ReducedResolution, reduced_settings
from .constants import (IMAGE_UNITS, MERGE_KERNELS, RECONSTRUCT_BLOCKS, STORAGE_BINDINGS, TEXTURE_UNITS, UNIFORM_BLOCKS, WORK_COUNTERS,
                        glsl_float_array)
from .settings import ESTIMATORS, THICKNESS_MODES, Settings, make_settings
from .shaders import ShaderLibrary
from .uniform_block import LINES

# How each setting reaches the GPU, decided here and nowhere else:
#   layout:  sizes the line layout, the record buffer or the sweep's segments and checkpoints
#            (a change reallocates them);
#   variant: a compile-time switch of the shaders (one cached program per combination);
#   block:   a per-run value of the Frame or Lines uniform block.
GPU_ROLES = {
    "directions": ("layout", "block"),
    "line_spacing": ("layout",),
    "sample_spacing": ("layout", "block"),
    "guard_band": ("layout", "block"),
    "estimator": ("layout", "variant"),      # the cosine records hold two values
    "falloff": ("variant",),
    "occluders": ("variant",),
    "stack_capacity": ("layout", "variant"),  # a checkpoint holds a full stack
    "segment_length": ("layout", "variant", "block"),
    "radius": ("block",),
    "depth_tolerance": ("block",),
    "interleave": ("layout", "variant"),     # the reconstruction stage runs when > 1
    "dense_occluders": ("layout", "variant"),  # the samples per receiver size the segments
    "thickness": ("variant", "block"),       # inf compiles the prior out
    "thickness_mode": ("variant",),
    "bent_normals": ("layout", "variant"),   # wider records, an output texture
    "multi_bounce": ("layout", "variant"),   # the lighting stage and its output
    "specular_occlusion": ("layout", "variant"),
    "strength": ("block",),                  # applied by the last stage, which runs when != 1
    "resolution": ("layout",),               # a pass of the reduced size and the stages around it
    "block_merge": ("layout", "variant"),    # no reconstruction stage (nor its input) at a reduced size
}

# Where the receiver normals come from (the sweep's NORMALS switch).
NO_NORMALS, APP_NORMALS, NORMALS_FROM_DEPTH = 0, 1, 2


def shader_variant(settings: Settings) -> dict:
    """The compile-time switches the settings select (shared by the sweep and the gather)."""
    return dict(FALLOFF_QUADRATIC=int(settings.falloff == "quadratic"),
                ESTIMATOR=ESTIMATORS.index(settings.estimator), INTERLEAVE=settings.interleave,
                BENT_NORMALS=int(settings.computes_bent_normals))


def record_bytes(settings: Settings) -> int:
    """Bytes of one record (a pixel's result for one orientation, glsl/core/lines.glsl):
    (occlusion, measure) for the cosine estimator, the obscurance alone for the others; with
    bent normals also two moments."""
    return 16 if settings.computes_bent_normals else 8 if settings.estimator == "cosine" else 4


def sweep_variant(settings: Settings, normal_source: int, plan: segments.SegmentPlan) -> dict:
    return dict(shader_variant(settings), NORMALS=normal_source, STACK_CAPACITY=settings.stack_capacity,
                OCCLUDERS=int(settings.occluders == "stack"), SEGMENTED=int(plan.segmented),
                OCCLUDER_SAMPLES=settings.samples_per_receiver,
                THICKNESS=1 + THICKNESS_MODES.index(settings.thickness_mode) if settings.has_thickness else 0)


def lines_values(settings: Settings, orientations: list, plan: segments.SegmentPlan, band: RecordBand) -> dict:
    """The fields of the Lines uniform block (``band``: the rows the records buffer holds)."""
    return dict(u_orientation_count=len(orientations), u_sample_spacing=settings.sample_spacing,
                u_set_size=settings.orientation_count, u_total_lines=layout.total_lines(orientations),
                u_segment_length=plan.length, u_segment_count=plan.count,
                u_thickness=settings.thickness if settings.has_thickness else 0.0,
                u_record_rows=(band.first, band.count), u_gather_rows=(band.start, band.end))


class RecordBand(NamedTuple):
    """Output rows [first, first + count) whose records the buffer holds in one sweep, and the
    rows [start, end) the gather fills from them (the rest is the taps' margin)."""
    first: int
    count: int
    start: int
    end: int


def record_margin(settings: Settings) -> int:
    """Output rows beyond a pixel's own that the gather's taps read records from: a line
    spacing and a sample spacing of sub-image rows either way, each INTERLEAVE texel rows."""
    return settings.interleave * (math.ceil(settings.line_spacing) + settings.sample_spacing + 1) + 1


def record_bands(height: int, row_bytes: int, margin: int, limit: int, step: int = 1) -> list:
    """The frame's rows in bands whose records fit one storage block of ``limit`` bytes
    (GL_MAX_SHADER_STORAGE_BLOCK_SIZE); one band when the whole frame's fit. Each band but the
    last holds a multiple of ``step`` rows (the gather's blocks never straddle two)."""
    if height * row_bytes <= limit:
        return [RecordBand(0, height, 0, height)]
    rows = (limit // row_bytes - 2 * margin) // step * step
    if rows < 1:
        raise ValueError(f"the records of {2 * margin + 1} output rows ({(2 * margin + 1) * row_bytes} bytes) exceed "
                         f"this context's GL_MAX_SHADER_STORAGE_BLOCK_SIZE ({limit}): use a narrower frame, fewer "
                         f"directions or no bent normals")
    bands = []
    for start in range(0, height, rows):
        end = min(height, start + rows)
        first, last = max(0, start - margin), min(height, end + margin)
        bands.append(RecordBand(first, last - first, start, end))
    return bands


GOLDEN_FRACTION = 0.6180339887498949
MAX_FRAME = 2 ** 53   # |frame| below this: frame * GOLDEN_FRACTION keeps a fraction in float64


def check_frame(frame) -> int | None:
    """``run``'s frame as a Python int (numpy integers too), or None; one-line errors."""
    if frame is None:
        return None
    if isinstance(frame, bool) or not hasattr(frame, "__index__"):
        raise TypeError(f"frame must be an integer or None, got {type(frame).__name__}")
    frame = operator.index(frame)
    if not -MAX_FRAME < frame < MAX_FRAME:
        raise ValueError(f"frame must be an integer in (-2**53, 2**53), got one of {frame.bit_length()} bits")
    return frame


def frame_rotation(frame: int | None, interleave: int) -> float:
    """The per-frame turn of every direction set, a fraction of the angle between two
    orientations: 0 for the static (deterministic) mode, else the golden-ratio sequence over
    the gap between neighbouring sets' directions, so frames accumulated by the app fill it
    evenly."""
    if frame is None:
        return 0.0
    return math.fmod(frame * GOLDEN_FRACTION, 1.0) / (interleave * interleave)


class LSAOPass(ComputePass):
    """Line-Sweep Ambient Obscurance over an app's depth buffer.

    ``LSAOPass(ctx, size, **settings)`` allocates everything for an output of ``size`` =
    (width, height) pixels; the depth input must be ``size + 2 * guard_band`` on each axis.
    ``run(depth, projection, normals=None)`` returns :attr:`visibility`, an ``r32f`` texture
    of ``size`` holding V in [0, 1] (1 = unoccluded, sky = 1), rows in GL order. It is the same
    texture object for the pass's life while the size stays (an ``update()`` that rebuilds keeps
    it); ``resize()`` to a new size releases it and makes another: take run()'s return again.

    run's inputs:
        depth: the app's depth texture (``ctx.depth_texture``: window-space depth), or a
            1-channel 32-bit float texture (f4, R32F) of window depth (``linear_depth=False``)
            or of linear view depth, the positive distance along -z (``linear_depth=True``, the
            default for non-depth textures); half floats (f2) are refused, too coarse for AO.
            Size: output size plus the guard band on each side.
            Either may be multisampled (2 to 16 samples, an MSAA app's own target): each
            pixel takes the nearest of its samples that is not sky (the surface in front:
            an average would lie on no surface, a floating ridge along every silhouette).
            Far-plane depth and non-finite values are sky (and linear depth <= 0). A float
            texture of window depth is range-checked on the first run that reads it (each
            texture the pass has not seen, multisampled too; never per frame): finite values
            outside [0, 1] raise ValueError (pass ``linear_depth=True``).
        projection: 4x4, the matrix that produced ``depth`` (covering the guard band); see
            :mod:`lsao_gl.projection` for the convention (pyrr's works as is).
        normals: optional view-space unit normals, same size as ``depth``, 3 or 4 channels;
            float textures hold n, 8-bit textures hold n * 0.5 + 0.5. Without them (and for a
            normal-using estimator) a reconstruction stage derives them from depth.
        albedo: with ``multi_bounce`` only (required then): the surface colour, linear, same
            size as ``depth``, 3 or 4 channels (rgb used).
        roughness: with ``specular_occlusion`` only (required then): a number in [0, 1] or a
            texture the size of ``depth`` (red channel), perceptual roughness (GGX alpha = r^2).

    Outputs besides :attr:`visibility`, each allocated only when its setting asks for it (else
    None): :attr:`bent_normals` (RGBA16F: xyz view-space unit bent normal, w = V; sky
    (0, 0, 1, 1)), :attr:`multi_bounce` (RGBA16F: rgb multi-bounce visibility, w = V),
    :attr:`specular_occlusion` (R16F, 1 = unoccluded).

    The pass owns its textures, buffers, sampler and programs and frees them in
    :meth:`release` (or at the end of a ``with`` block); it never releases the app's objects.
    It binds its own sampler over the texture units it reads and clears it afterwards, so the
    app's textures keep their own sampling state.
    """

    def __init__(self, ctx: moderngl.Context, size, *, settings: Settings | None = None,
                 shaders: ShaderLibrary | None = None, upsampled: bool = False, **overrides) -> None:
        self.settings = make_settings(settings, **overrides)
        self.upsampled = bool(upsampled)
        """Whether an upsample whose tent evens out the direction sets follows this pass (the pass
        of a reduced resolution, :mod:`lsao_gl.reduced`): with ``block_merge`` its gather then
        merges each 2 x 2 block (:attr:`merges_in_blocks`)."""
        self.count_work = False
        """Benchmark aid: when True, each run counts the sweep's work (:meth:`work_counts`), at
        the cost of a slower sweep variant."""
        super().__init__(ctx, size, self.settings.guard_band, shaders)

    @property
    def radius(self) -> float:
        return self.settings.radius

    @property
    def merges_in_blocks(self) -> bool:
        """Whether the gather merges each pixel's 2 x 2 block (Settings.block_merge) in place of
        the reconstruction stage: only before an upsample's tent, and with 2 x 2 sets."""
        s = self.settings
        return self.upsampled and s.block_merge and s.interleave == 2

    @property
    def reconstructs(self) -> bool:
        """Whether the reconstruction stage merges the interleaved sets (glsl/core/reconstruct.comp)."""
        return self.settings.interleave > 1 and not self.merges_in_blocks

    @property
    def depth_tolerance(self) -> float:
        return self.settings.depth_tolerance

    @property
    def strength(self) -> float:
        return self.settings.strength

    def _linearizes(self) -> bool:
        return self.settings.resolution == 1.0

    def _build(self) -> None:
        s = self.settings
        self.bent_normals = self.multi_bounce = self.specular_occlusion = None
        if s.multi_bounce:
            self.multi_bounce = self._output_texture(4)
        self._normals_from_depth = self._counters = None      # allocated on the first run that needs them
        self._rotation = None
        self.reduced = None
        """At a ``resolution`` below 1: the pass of the reduced size and the stages around it
        (:class:`lsao_gl.reduced.ReducedResolution`); its line layout is that pass's."""
        if s.resolution != 1.0:
            # the same class (and so the same stage variants) at the reduced size, shaders shared
            self.reduced = ReducedResolution(
                self, s.reduction, lambda size, guard: type(self)(self.ctx, size, settings=reduced_settings(s, guard),
                                                                  shaders=self.shaders, upsampled=True),
                normals=s.estimator != "paper")
            self._objects.append(self.reduced)
            return
        w, h = self.size
        width = record_bytes(s)
        self.record_bands = record_bands(h, width * s.orientation_count * w, record_margin(s),
                                         self._storage_block_limit(), 2 if self.merges_in_blocks else 1)
        """Row bands of one sweep and gather each (one unless the records exceed a storage block)."""
        self._records = self.ctx.buffer(reserve=width * s.orientation_count * w * max(b.count for b in self.record_bands))
        self._objects.append(self._records)
        self._unmerged = self._unmerged_bent = None
        if s.interleave > 1 and not self.merges_in_blocks:   # (z, V, octahedral normal) per pixel: gather.comp
            self._unmerged = self.ctx.texture(self.size, 4, dtype="f4")
            self._objects.append(self._unmerged)
            if s.computes_bent_normals:   # each pixel's own set's bent normal, merged like V
                self._unmerged_bent = self.ctx.buffer(reserve=16 * w * h)
                self._objects.append(self._unmerged_bent)
        if s.computes_bent_normals:
            self.bent_normals = self._output_texture(4)
        if s.specular_occlusion:
            self.specular_occlusion = self._output_texture(1)
        self._orient_buffer = self._segment_table = self._lines_block = self._checkpoints = None
        self._rotation = None
        self._set_rotation(0.0)

    def _replace(self, name: str, new) -> None:
        old = getattr(self, name)
        if old is not None:
            self._objects.remove(old)
            old.release()
        setattr(self, name, new)
        if new is not None:
            self._objects.append(new)

    def _set_rotation(self, rotation: float) -> None:
        """Lay the lines and their segments out for direction sets turned by ``rotation``
        (see frame_rotation)."""
        if self.reduced is not None:
            self.reduced.inner._set_rotation(rotation)
            self._rotation = rotation
            return
        if rotation == self._rotation:
            return
        s = self.settings
        self.orientations = layout.orientations(s.directions, s.line_spacing, s.sample_spacing, self.input_size,
                                                s.guard_band, s.interleave, rotation)
        self.total_lines = layout.total_lines(self.orientations)
        self.segments = segments.plan(s, self.orientations, self.input_size,
                                      self.ctx.info["GL_MAX_SHADER_STORAGE_BLOCK_SIZE"],
                                      segments.target_invocations(self.ctx.info))
        """How the sweep splits its lines into invocations (:class:`lsao_gl.segments.SegmentPlan`)."""
        self._replace("_orient_buffer", self.ctx.buffer(layout.pack(self.orientations)))
        self._replace("_segment_table", self.ctx.buffer(self.segments.table().tobytes()))
        self._replace("_lines_block", self.ctx.buffer(self._lines_bytes(s, self.record_bands[0])))
        need = segments.checkpoint_bytes(self.segments.count, s.stack_capacity) if self.segments.segmented else 0
        have = self._checkpoints.size if self._checkpoints is not None else 0
        if need > have or (need == 0 and have):
            self._replace("_checkpoints", self.ctx.buffer(reserve=need) if need else None)
        self._rotation = rotation

    def run(self, depth: moderngl.Texture, projection, normals: moderngl.Texture | None = None, *,
            linear_depth: bool | None = None, frame: int | None = None, albedo: moderngl.Texture | None = None,
            roughness=None) -> moderngl.Texture:
        """Compute visibility and the outputs the settings ask for (see the class docstring).
        ``frame``: None (the default) keeps every run's directions the same (deterministic,
        temporally stable); an app that accumulates frames passes its frame counter, and each
        frame turns the direction sets by a further fraction (a golden-ratio sequence), so the
        accumulated result sees ever more directions."""
        self._check_alive("run")
        frame = check_frame(frame)
        self._lighting_inputs = (albedo, roughness)
        rotation = frame_rotation(frame, self.settings.interleave)
        if rotation != self._rotation:
            with glstate.kept_bindings(self.ctx):   # new line buffers, outside run's own state snapshot
                self._set_rotation(rotation)
        return super().run(depth, projection, normals, linear_depth=linear_depth)

    def _gather_variant(self, source: int) -> dict:
        """The gather's compile-time switches: its output (merged by the reconstruction or not,
        with the normals from ``source`` the merge weighs by) and, at line and sample spacing 1,
        the pixel's own records in place of the taps."""
        s = self.settings
        merge = self.reconstructs
        unit_spacing = s.line_spacing == 1 and s.sample_spacing == 1
        pixel_bytes = record_bytes(s) * s.orientation_count
        # unit spacing reads a pixel's own records, in 16-byte chunks where they fill them
        chunks = pixel_bytes // 16 if unit_spacing and not s.computes_bent_normals and pixel_bytes % 16 == 0 else 0
        return dict(shader_variant(s), RECONSTRUCT=int(merge), BLOCK_MERGE=int(self.merges_in_blocks),
                    UNIT_SPACING=int(unit_spacing), RECORD_CHUNKS=chunks, RECORD_BYTES=record_bytes(s),
                    NORMALS=source if merge or self.merges_in_blocks else NO_NORMALS)

    def allocated_bytes(self) -> dict:
        sizes = super().allocated_bytes()
        if self.reduced is not None:
            sizes.update(self.reduced.allocated_bytes())
        return sizes

    def _output_texture(self, components: int) -> moderngl.Texture:
        texture = self.ctx.texture(self.size, components, dtype="f2")
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._objects.append(texture)
        return texture

    def update(self, **overrides) -> None:
        """Change settings; size-dependent resources are rebuilt only when needed. The
        :attr:`visibility` texture stays the same object (run()'s return stays valid), but a
        changed setting leaves no current result: read() raises until the next run()."""
        self._check_alive("update")
        new = self.settings.replace(**overrides)
        changed = {k for k in GPU_ROLES if getattr(new, k) != getattr(self.settings, k)}
        if new.guard_band != self.guard_band:
            check_input_size(self.size, new.guard_band)     # before anything is freed
        self.settings = new
        self.guard_band = new.guard_band
        if any("layout" in GPU_ROLES[k] for k in changed):
            self._stale = self._stale or "update() rebuilt the output"
            self._reallocate()
        elif changed:
            # The last result was computed with the old value (strength too: V^p is applied
            # by the run), so it is not the current settings' result.
            self._stale = self._stale or f"update() changed {', '.join(sorted(changed))} since the last run"
            if self.reduced is not None:     # its layout unchanged: the reduced pass follows
                inner = self.reduced.inner
                inner.update(**{k: v for k, v in dataclasses.asdict(reduced_settings(new, inner.guard_band)).items()
                                if getattr(inner.settings, k) != v})
            elif any("block" in GPU_ROLES[k] for k in changed):   # the Lines block holds some of them
                with glstate.kept_bindings(self.ctx):
                    self._lines_block.write(self._lines_bytes(new, self.record_bands[0]))

    def _check_extra(self, normals) -> None:
        s = self.settings
        albedo, roughness = getattr(self, "_lighting_inputs", (None, None))
        if s.multi_bounce:
            if albedo is None:
                raise ValueError("multi_bounce needs run(..., albedo=texture)")
            self._check_input("albedo", albedo, 3)
        elif albedo is not None:
            raise ValueError("albedo is read only with multi_bounce=True")
        if s.specular_occlusion:
            if roughness is None:
                raise ValueError("specular_occlusion needs run(..., roughness=number in [0, 1] or texture)")
            if isinstance(roughness, moderngl.Texture):
                self._check_input("roughness", roughness, 1)
            elif isinstance(roughness, bool) or not isinstance(roughness, (int, float)) or not 0 <= roughness <= 1:
                raise ValueError(f"roughness must be a number in [0, 1] or a texture, got {roughness!r}")
        elif roughness is not None:
            raise ValueError("roughness is read only with specular_occlusion=True")

    def _check_input(self, name: str, texture, components: int) -> None:
        if not isinstance(texture, moderngl.Texture):
            raise TypeError(f"{name} must be a moderngl.Texture, got {type(texture).__name__}")
        if texture.depth or texture.samples or texture.components < components or texture.dtype not in ("f1", "f2", "f4"):
            raise ValueError(f"{name} must be a single-sampled f1/f2/f4 texture of at least {components} channel(s)")
        if texture.size != self.input_size:
            raise ValueError(f"{name} is {texture.size[0]}x{texture.size[1]}, expected the depth input's "
                             f"{self.input_size[0]}x{self.input_size[1]}")

    def _normal_source(self, normals) -> int:
        if self.settings.estimator == "paper":
            return NO_NORMALS
        return APP_NORMALS if normals is not None else NORMALS_FROM_DEPTH

    def _storage_block_limit(self) -> int:
        return int(self.ctx.info["GL_MAX_SHADER_STORAGE_BLOCK_SIZE"])

    def _lines_bytes(self, settings: Settings, band: RecordBand) -> bytes:
        return LINES.pack(lines_values(settings, self.orientations, self.segments, band))

    def _bind_lines(self) -> None:
        self._lines_block.bind_to_uniform_block(UNIFORM_BLOCKS["LINES"])
        self._records.bind_to_storage_buffer(STORAGE_BINDINGS["RECORDS"])
        self._orient_buffer.bind_to_storage_buffer(STORAGE_BINDINGS["ORIENTATIONS"])
        self._segment_table.bind_to_storage_buffer(STORAGE_BINDINGS["SEGMENTS"])
        if self._checkpoints is not None:
            self._checkpoints.bind_to_storage_buffer(STORAGE_BINDINGS["CHECKPOINTS"])

    def _compute(self, normals) -> None:
        s = self.settings
        source = self._normal_source(normals)
        if source == NORMALS_FROM_DEPTH:
            if self._normals_from_depth is None:
                self._normals_from_depth = self.ctx.buffer(reserve=16 * self.input_size[0] * self.input_size[1])
                self._objects.append(self._normals_from_depth)
            from_depth = self.shaders.compute("core/normals.comp", **self._view_z_defines())
            self._normals_from_depth.bind_to_storage_buffer(STORAGE_BINDINGS["NORMALS"])
            self._stage("normals", from_depth, grid_groups(self.input_size))
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        if self.reduced is not None:
            self.reduced.compute(source, normals, self._projection)
        else:
            self._visibility(source, normals)
        if s.multi_bounce or s.specular_occlusion or s.strength != 1.0:
            self.ctx.memory_barrier(moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT)
            self._lighting(source, normals)

    def _visibility(self, source: int, normals) -> None:
        """The sweep, the gather and (with interleaved sets) the reconstruction into
        :attr:`visibility` (and :attr:`bent_normals`); normals from depth are bound."""
        s = self.settings
        variant = sweep_variant(s, source, self.segments)
        if self.count_work:
            if self._counters is None:
                self._counters = self.ctx.buffer(reserve=8 * len(WORK_COUNTERS))
                self._objects.append(self._counters)
            self._counters.clear()
            self._counters.bind_to_storage_buffer(STORAGE_BINDINGS["COUNTERS"])
            variant["COUNT_WORK"] = 1
        self._bind_lines()
        if self.segments.segmented:
            state = self.shaders.compute("core/sweep.comp", SWEEP_STATE=1, **variant)
            if source == APP_NORMALS and s.has_thickness:   # the thickness prior's links read normals
                self._bind_normals(state, normals)
            self._stage("sweep_state", state, ((2 * self.total_lines + 63) // 64,))
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        sweep = self.shaders.compute("core/sweep.comp", SWEEP_STATE=0, **variant)
        if source == APP_NORMALS:
            self._bind_normals(sweep, normals)
        merge = self.reconstructs
        gather = self.shaders.compute("core/gather.comp", **self._gather_variant(source))
        if (merge or self.merges_in_blocks) and source == APP_NORMALS:
            self._bind_normals(gather, normals)
        if merge:       # the gather's outputs (the sweep binds none of these)
            self._unmerged.bind_to_image(IMAGE_UNITS["AUX"], read=False, write=True)
            if self._unmerged_bent is not None:
                self._unmerged_bent.bind_to_storage_buffer(STORAGE_BINDINGS["BENT_NORMALS"])
        else:
            self._bind_output()
            if self.bent_normals is not None:
                self.bent_normals.bind_to_image(IMAGE_UNITS["BENT_NORMALS"], read=False, write=True)
        banded = len(self.record_bands) > 1
        for band in self.record_bands:
            if banded:
                self._lines_block.write(self._lines_bytes(s, band))
            self._stage("sweep", sweep, ((self.segments.count + 63) // 64,))
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
            self._stage("gather", gather, grid_groups(blocks_over(self.size, (2, 2))) if self.merges_in_blocks
                        else self._pixel_groups())
            if banded:      # the next band's sweep overwrites the records this gather reads
                self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        if banded:
            self._lines_block.write(self._lines_bytes(s, self.record_bands[0]))
        if merge:
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
            block = RECONSTRUCT_BLOCKS[s.interleave]
            reconstruct = self.shaders.compute("core/reconstruct.comp", NORMALS=source, INTERLEAVE=s.interleave,
                                               BENT_NORMALS=int(s.computes_bent_normals), BLOCK_X=block[0],
                                               BLOCK_Y=block[1],
                                               MERGE_KERNEL=glsl_float_array(MERGE_KERNELS[s.interleave]))
            self.ctx.memory_barrier(moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT)
            self._unmerged.bind_to_image(IMAGE_UNITS["AUX"], read=True, write=False)
            self._bind_output()
            if self.bent_normals is not None:
                self.bent_normals.bind_to_image(IMAGE_UNITS["BENT_NORMALS"], read=False, write=True)
            self._stage("reconstruct", reconstruct, grid_groups(blocks_over(self.size, block)))

    def _lighting(self, source: int, normals) -> None:
        s = self.settings
        albedo, roughness = self._lighting_inputs
        rough_map = isinstance(roughness, moderngl.Texture)
        program = self.shaders.compute("core/lighting.comp", MULTI_BOUNCE=int(s.multi_bounce),
                                       SPECULAR_OCCLUSION=int(s.specular_occlusion), NORMALS=source,
                                       ROUGHNESS_TEXTURE=int(rough_map), BENT_NORMALS=int(s.computes_bent_normals),
                                       **self._view_z_defines())
        self.visibility.bind_to_image(IMAGE_UNITS["OUTPUT"], read=True, write=True)   # V^strength in place
        if self.bent_normals is not None:
            self.bent_normals.bind_to_image(IMAGE_UNITS["BENT_NORMALS"], read=True, write=True)
        if s.multi_bounce:
            self._sampler.use(TEXTURE_UNITS["ALBEDO"])
            albedo.use(TEXTURE_UNITS["ALBEDO"])
            self.multi_bounce.bind_to_image(IMAGE_UNITS["MULTI_BOUNCE"], read=False, write=True)
        if s.specular_occlusion:
            self.specular_occlusion.bind_to_image(IMAGE_UNITS["SPECULAR"], read=False, write=True)
            if rough_map:
                self._sampler.use(TEXTURE_UNITS["ROUGHNESS"])
                roughness.use(TEXTURE_UNITS["ROUGHNESS"])
            else:
                self._set(program, {"u_roughness": float(roughness)})
            if source == APP_NORMALS:
                self._bind_normals(program, normals)
        try:
            self._stage("lighting", program, self._pixel_groups())
        finally:
            for unit in ("ALBEDO", "ROUGHNESS"):
                self._sampler.clear(TEXTURE_UNITS[unit])

    def work_counts(self) -> dict:
        """Benchmark aid: what the sweep did in the last run with :attr:`count_work` set, per
        stage (``"sweep"``, and ``"sweep_state"`` when segmented): {name: count} for the names of
        :data:`lsao_gl.constants.WORK_COUNTERS`, summed over every line and direction."""
        self._check_alive("work_counts")
        if self.reduced is not None:
            return self.reduced.inner.work_counts()
        if self._counters is None:
            raise RuntimeError("work_counts needs a run with count_work = True")
        counts = np.frombuffer(self._counters.read(), np.uint32).astype(np.int64).reshape(2, len(WORK_COUNTERS))
        stages = ("sweep", "sweep_state") if self.segments.segmented else ("sweep",)
        return {stage: dict(zip(WORK_COUNTERS, (int(c) for c in counts[i]))) for i, stage in enumerate(stages)}

    def checkpoint_depths(self) -> np.ndarray | None:
        """Benchmark aid: the stack depth stored at every segment boundary by the last run
        (int, one per (direction, segment) that starts from a stored stack), or None when
        the sweep is not segmented."""
        self._check_alive("checkpoint_depths")
        if self.reduced is not None:
            return self.reduced.inner.checkpoint_depths()
        if self._checkpoints is None:
            return None
        n, cap = self.segments.count, self.settings.stack_capacity
        slots = np.frombuffer(self._checkpoints.read(), np.float32).reshape(segments.CHECKPOINT_DIRECTIONS, cap + 1,
                                                                           n, 4)
        stored = self.segments.stored_checkpoints()
        return slots[:, 0, :, 0][stored].astype(np.int64)
