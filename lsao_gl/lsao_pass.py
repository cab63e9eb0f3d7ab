"""The LSAO pass: depth in -> linearize -> sweep -> gather -> visibility texture out."""
from __future__ import annotations

import math
import time

import moderngl
import numpy as np

from . import layout
from .context import check_context
from .projection import Projection
from .settings import Settings, make_settings
from .shaders import ShaderLibrary

# Texture formats the pass reads (moderngl dtype strings).
_DEPTH_DTYPES = ("f1", "f2", "f4", "u2", "u4")
_NORMAL_DTYPES = ("f1", "f2", "f4")


class LSAOPass:
    """Line-Sweep Ambient Obscurance over an app's depth buffer.

    ``LSAOPass(ctx, size, **settings)`` allocates everything for an output of ``size`` =
    (width, height) pixels; the depth input must be ``size + 2 * guard_band`` on each axis.
    ``run(depth, projection, normals=None)`` returns :attr:`visibility`, an ``r32f`` texture
    of ``size`` holding V in [0, 1] (1 = unoccluded, sky = 1), rows in GL order.

    The pass owns its textures, buffers, sampler and programs and frees them in
    :meth:`release` (or at the end of a ``with`` block); it never releases the app's objects.
    It binds its own sampler over the texture units it reads and clears it afterwards, so the
    app's textures keep their own sampling state.
    """

    def __init__(self, ctx: moderngl.Context, size, *, settings: Settings | None = None,
                 shaders: ShaderLibrary | None = None, **overrides) -> None:
        check_context(ctx)
        self.settings = make_settings(settings, **overrides)
        self.size = _check_size(size)
        self.ctx = ctx
        self._own_shaders = shaders is None
        self.shaders = shaders or ShaderLibrary(ctx)
        self.timings: dict = {}
        """Milliseconds per stage of the last :meth:`run` when :attr:`profile` is set."""
        self.profile = False
        self._objects: list = []
        self._sampler = ctx.sampler(filter=(moderngl.NEAREST, moderngl.NEAREST), compare_func="",
                                    repeat_x=False, repeat_y=False)
        self._build()

    # ---- lifetime ------------------------------------------------------------------------

    def _build(self) -> None:
        s = self.settings
        w, h = self.size
        self.input_size = (w + 2 * s.guard_band, h + 2 * s.guard_band)
        if max(self.input_size) > layout.MAX_SIZE:
            raise ValueError(f"input size {self.input_size} exceeds {layout.MAX_SIZE} texels per side")
        self.orientations = layout.orientations(s.directions, s.line_spacing, s.sample_spacing, self.input_size)
        self.total_lines = layout.total_lines(self.orientations)
        ctx = self.ctx
        self._view_z = ctx.buffer(reserve=4 * self.input_size[0] * self.input_size[1])
        self.visibility = ctx.texture(self.size, 1, dtype="f4")
        self.visibility.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._records = ctx.buffer(reserve=4 * len(self.orientations) * w * h)
        self._orient_buffer = ctx.buffer(layout.pack(self.orientations))
        self._objects = [self._view_z, self.visibility, self._records, self._orient_buffer]

    def _free(self) -> None:
        for obj in self._objects:
            obj.release()
        self._objects = []

    def update(self, **overrides) -> None:
        """Change settings; size-dependent resources are rebuilt only when needed."""
        new = self.settings.replace(**overrides)
        rebuild = (new.directions, new.line_spacing, new.sample_spacing, new.guard_band) != (
            self.settings.directions, self.settings.line_spacing, self.settings.sample_spacing, self.settings.guard_band)
        self.settings = new
        if rebuild:
            self._free()
            self._build()

    def resize(self, size) -> None:
        """Reallocate for a new output size (the app's window was resized)."""
        size = _check_size(size)
        if size != self.size:
            self.size = size
            self._free()
            self._build()

    def release(self) -> None:
        self._free()
        if self._sampler is not None:
            self._sampler.release()
            self._sampler = None
        if self._own_shaders:
            self.shaders.release()

    def __enter__(self) -> "LSAOPass":
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    # ---- running -------------------------------------------------------------------------

    def run(self, depth: moderngl.Texture, projection, normals: moderngl.Texture | None = None, *,
            linear_depth: bool | None = None) -> moderngl.Texture:
        """Compute visibility into :attr:`visibility` and return it.

        depth: the app's depth texture (``ctx.depth_texture``: window-space depth), or a
            1-channel float texture of window depth (``linear_depth=False``) or of linear view
            depth, the positive distance along -z (``linear_depth=True``, the default for
            non-depth textures). Size: output size plus the guard band on each side.
            Far-plane depth, out-of-range and non-finite values are sky.
        projection: 4x4, the matrix that produced ``depth`` (covering the guard band); see
            :mod:`lsao_gl.projection` for the convention (pyrr's works as is).
        normals: optional view-space unit normals, same size as ``depth``, 3 or 4 channels;
            float textures hold n, 8-bit textures hold n * 0.5 + 0.5.
        """
        if self._sampler is None:
            raise RuntimeError("LSAOPass.run() after release()")
        projection = Projection(projection)
        linear = self._check_depth(depth, linear_depth)
        self._check_normals(normals)
        self._dispatch(depth, projection, normals, linear)
        return self.visibility

    @property
    def sampler(self) -> moderngl.Sampler:
        """The pass's own nearest, no-compare sampler (also fit for reading a depth texture)."""
        return self._sampler

    def _check_depth(self, depth, linear_depth) -> bool:
        if not isinstance(depth, moderngl.Texture):
            raise TypeError(f"depth must be a moderngl.Texture, got {type(depth).__name__}")
        if depth.samples:
            raise ValueError("multisampled depth is not supported: resolve it first")
        if depth.size != self.input_size:
            raise ValueError(f"depth is {depth.size[0]}x{depth.size[1]}, expected {self.input_size[0]}x"
                             f"{self.input_size[1]} (output {self.size[0]}x{self.size[1]} plus a guard band "
                             f"of {self.settings.guard_band} on each side)")
        if depth.depth:
            if linear_depth:
                raise ValueError("a depth texture holds window depth: linear_depth=True does not apply")
            return False
        if depth.components != 1 or depth.dtype not in ("f2", "f4"):
            raise ValueError(f"depth must be a depth texture or a 1-channel float texture (f2/f4), got "
                             f"{depth.components} channel(s) of {depth.dtype}")
        return True if linear_depth is None else bool(linear_depth)

    def _check_normals(self, normals) -> None:
        if normals is None:
            return
        if not isinstance(normals, moderngl.Texture):
            raise TypeError(f"normals must be a moderngl.Texture or None, got {type(normals).__name__}")
        if normals.depth or normals.components < 3 or normals.dtype not in _NORMAL_DTYPES:
            raise ValueError(f"normals must be a 3- or 4-channel f1/f2/f4 texture, got {normals.components} "
                             f"channel(s) of {normals.dtype}{' (depth)' if normals.depth else ''}")
        if normals.samples:
            raise ValueError("multisampled normals are not supported: resolve them first")
        if normals.size != self.input_size:
            raise ValueError(f"normals are {normals.size[0]}x{normals.size[1]}, expected the depth input's "
                             f"{self.input_size[0]}x{self.input_size[1]}")

    def _program(self, name: str, **defines) -> moderngl.ComputeShader:
        return self.shaders.compute(name, **defines)

    def _set_common(self, program, projection: Projection) -> None:
        values = dict(projection.uniforms())
        values.update(u_input_size=self.input_size, u_output_size=self.size, u_guard=self.settings.guard_band,
                      u_radius=self.settings.radius, u_orientation_count=len(self.orientations),
                      u_sample_spacing=self.settings.sample_spacing, u_far_depth=projection.far_depth,
                      u_total_lines=self.total_lines, u_depth_tolerance=self.settings.depth_tolerance)
        for name, value in values.items():
            if name in program:
                program[name].value = value

    @property
    def timer(self) -> str:
        """How :attr:`timings` are measured: ``"gpu"`` (timer queries) or ``"cpu"``
        (perf_counter around dispatch + finish, on software renderers where queries mean
        nothing because compute runs synchronously inside the dispatch)."""
        renderer = self.ctx.info.get("GL_RENDERER", "").lower()
        return "cpu" if any(w in renderer for w in ("llvmpipe", "softpipe", "swiftshader")) else "gpu"

    def _stage(self, name: str, program, groups) -> None:
        if "u_group_stride" in program:
            program["u_group_stride"].value = _coprime_stride(groups[0])
        if not self.profile:
            program.run(*groups)
            return
        if self.timer == "gpu":
            query = self.ctx.query(time=True)
            with query:
                program.run(*groups)
            self.timings[name] = query.elapsed / 1e6
            return
        self.ctx.finish()
        start = time.perf_counter()
        program.run(*groups)
        self.ctx.finish()
        self.timings[name] = (time.perf_counter() - start) * 1e3

    def _dispatch(self, depth, projection, normals, linear: bool) -> None:
        s = self.settings
        iw, ih = self.input_size
        falloff = dict(FALLOFF_QUADRATIC=int(s.falloff == "quadratic"))
        sampler = self._sampler
        self.timings = {}
        try:
            # depth in
            lin = self._program("linearize.comp", LINEAR_DEPTH=int(linear), **falloff)
            self._set_common(lin, projection)
            sampler.use(1)
            depth.use(1)
            self._view_z.bind_to_storage_buffer(2)
            self._stage("linearize", lin, ((iw + 7) // 8, (ih + 7) // 8))
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
            # sweep
            sweep = self._program("sweep.comp", USE_NORMALS=int(normals is not None),
                                  STACK_CAPACITY=s.stack_capacity, **falloff)
            self._set_common(sweep, projection)
            if normals is not None:
                sampler.use(1)
                normals.use(1)
                sweep["u_normals_unorm"].value = int(normals.dtype == "f1")
            self._records.bind_to_storage_buffer(0)
            self._orient_buffer.bind_to_storage_buffer(1)
            self._stage("sweep", sweep, ((self.total_lines + 63) // 64,))
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
            # gather -> AO out
            gather = self._program("gather.comp", **falloff)
            self._set_common(gather, projection)
            self.visibility.bind_to_image(0, read=False, write=True)
            self._stage("gather", gather, (((self.size[0] + 7) // 8) * ((self.size[1] + 7) // 8),))
            # The app samples or reads the result next.
            self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT
                                    | moderngl.TEXTURE_UPDATE_BARRIER_BIT | moderngl.FRAMEBUFFER_BARRIER_BIT)
        finally:
            sampler.clear(1)
        if self.profile:
            self.timings["total"] = sum(self.timings.values())

    def run_memory_floor(self, projection) -> None:
        """Benchmark kernel: the sweep's reads and writes without its stack logic. Reads the
        view z of the previous :meth:`run`."""
        program = self._program("memory_floor.comp")
        self._set_common(program, Projection(projection))
        self._view_z.bind_to_storage_buffer(2)
        self._records.bind_to_storage_buffer(0)
        self._orient_buffer.bind_to_storage_buffer(1)
        self._stage("memory_floor", program, ((self.total_lines + 63) // 64,))

    def read(self) -> np.ndarray:
        """The visibility as a float32 (height, width) array, row 0 = bottom."""
        return np.frombuffer(self.visibility.read(), dtype=np.float32).reshape(self.size[1], self.size[0]).copy()


def _coprime_stride(n: int) -> int:
    """A stride near n / golden ratio that is coprime with n: a bijective scramble of 0..n-1."""
    stride = max(1, int(n * 0.6180339887))
    while math.gcd(stride, n) != 1:
        stride += 1
    return stride


def _check_size(size) -> tuple:
    try:
        w, h = (int(v) for v in size)
        if any(int(v) != v for v in size):
            raise ValueError
    except (TypeError, ValueError):
        raise TypeError(f"size must be (width, height) integers, got {size!r}") from None
    if w < 1 or h < 1 or max(w, h) > layout.MAX_SIZE:
        raise ValueError(f"size must be between 1x1 and {layout.MAX_SIZE}x{layout.MAX_SIZE}, got {w}x{h}")
    return w, h
