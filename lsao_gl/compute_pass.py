"""What every screen-space AO pass shares: input checks, depth in (linearize), timing,
uniforms, the visibility texture out, and explicit lifetimes."""
from __future__ import annotations

import abc
import math
import time

import moderngl
import numpy as np

from . import glstate, layout
from .context import check_context
from .projection import Projection
from .shaders import ShaderLibrary

_NORMAL_DTYPES = ("f1", "f2", "f4")


def check_size(size) -> tuple:
    try:
        w, h = (int(v) for v in size)
        if any(int(v) != v for v in size):
            raise ValueError
    except (TypeError, ValueError):
        raise TypeError(f"size must be (width, height) integers, got {size!r}") from None
    if w < 1 or h < 1 or max(w, h) > layout.MAX_SIZE:
        raise ValueError(f"size must be between 1x1 and {layout.MAX_SIZE}x{layout.MAX_SIZE}, got {w}x{h}")
    return w, h


def coprime_stride(n: int) -> int:
    """A stride near n / golden ratio that is coprime with n: a bijective scramble of 0..n-1."""
    stride = max(1, int(n * 0.6180339887))
    while math.gcd(stride, n) != 1:
        stride += 1
    return stride


def timer_kind(ctx: moderngl.Context) -> str:
    """``"gpu"`` (timer queries) or ``"cpu"`` (perf_counter around the work + finish): on
    software renderers queries mean nothing, compute running synchronously in the dispatch."""
    renderer = ctx.info.get("GL_RENDERER", "").lower()
    return "cpu" if any(w in renderer for w in ("llvmpipe", "softpipe", "swiftshader")) else "gpu"


def timed(ctx: moderngl.Context, timings: dict, name: str, fn):
    """Run ``fn()``, storing its milliseconds in ``timings[name]``; returns fn's result."""
    if timer_kind(ctx) == "gpu":
        query = ctx.query(time=True)
        with query:
            result = fn()
        timings[name] = query.elapsed / 1e6
        return result
    ctx.finish()
    start = time.perf_counter()
    result = fn()
    ctx.finish()
    timings[name] = (time.perf_counter() - start) * 1e3
    return result


class ComputePass(abc.ABC):
    """Base of the AO passes. Subclasses allocate in :meth:`_build`, free in :meth:`_free`,
    and compute in :meth:`_compute` after the depth has been linearized."""

    def __init__(self, ctx: moderngl.Context, size, guard_band: int, shaders: ShaderLibrary | None) -> None:
        check_context(ctx)
        self.size = check_size(size)
        self.guard_band = guard_band
        self.ctx = ctx
        self._own_shaders = shaders is None
        self.shaders = shaders or ShaderLibrary(ctx)
        self.profile = False
        self.timings: dict = {}
        """Milliseconds per stage of the last run when :attr:`profile` is set."""
        self._sampler = ctx.sampler(filter=(moderngl.NEAREST, moderngl.NEAREST), compare_func="",
                                    repeat_x=False, repeat_y=False)
        self._objects: list = []
        self._allocate()

    # ---- lifetime ------------------------------------------------------------------------

    def _allocate(self) -> None:
        w, h = self.size
        g = self.guard_band
        self.input_size = (w + 2 * g, h + 2 * g)
        if max(self.input_size) > layout.MAX_SIZE:
            raise ValueError(f"input size {self.input_size} exceeds {layout.MAX_SIZE} texels per side")
        self._view_z = self.ctx.buffer(reserve=4 * self.input_size[0] * self.input_size[1])
        self.visibility = self.ctx.texture(self.size, 1, dtype="f4")
        self.visibility.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._objects = [self._view_z, self.visibility]
        self._build()

    def _build(self) -> None:
        """Subclass hook: allocate what depends on size and settings (append to _objects)."""

    def _reallocate(self) -> None:
        for obj in self._objects:
            obj.release()
        self._objects = []
        self._allocate()

    def resize(self, size) -> None:
        """Reallocate for a new output size (the app's window was resized)."""
        size = check_size(size)
        if size != self.size:
            self.size = size
            self._reallocate()

    def release(self) -> None:
        """Free everything this pass created (never the app's objects). Idempotent."""
        for obj in self._objects:
            obj.release()
        self._objects = []
        if self._sampler is not None:
            self._sampler.release()
            self._sampler = None
        if self._own_shaders:
            self.shaders.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    @property
    def sampler(self) -> moderngl.Sampler:
        """The pass's own nearest, no-compare sampler (also fit for reading a depth texture)."""
        return self._sampler

    # ---- inputs --------------------------------------------------------------------------

    def check_depth(self, depth, linear_depth) -> bool:
        """Validate a depth input; returns whether it holds linear view depth."""
        if not isinstance(depth, moderngl.Texture):
            raise TypeError(f"depth must be a moderngl.Texture, got {type(depth).__name__}")
        if depth.samples:
            raise ValueError("multisampled depth is not supported: resolve it first")
        if depth.size != self.input_size:
            raise ValueError(f"depth is {depth.size[0]}x{depth.size[1]}, expected {self.input_size[0]}x"
                             f"{self.input_size[1]} (output {self.size[0]}x{self.size[1]} plus a guard band "
                             f"of {self.guard_band} on each side)")
        if depth.depth:
            if linear_depth:
                raise ValueError("a depth texture holds window depth: linear_depth=True does not apply")
            return False
        if depth.components != 1 or depth.dtype not in ("f2", "f4"):
            raise ValueError(f"depth must be a depth texture or a 1-channel float texture (f2/f4), got "
                             f"{depth.components} channel(s) of {depth.dtype}")
        return True if linear_depth is None else bool(linear_depth)

    def check_normals(self, normals) -> None:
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

    # ---- running -------------------------------------------------------------------------

    def uniforms(self, projection: Projection) -> dict:
        """Values for the uniforms of glsl/common.glsl; subclasses add their own."""
        return dict(projection.uniforms(), u_input_size=self.input_size, u_output_size=self.size,
                    u_guard=self.guard_band, u_far_depth=projection.far_depth)

    def _set(self, program, values: dict) -> None:
        for name, value in values.items():
            if name in program:
                program[name].value = value

    @property
    def timer(self) -> str:
        """How :attr:`timings` are measured: see :func:`timer_kind`."""
        return timer_kind(self.ctx)

    def _stage(self, name: str, program, groups) -> None:
        if "u_group_stride" in program:
            program["u_group_stride"].value = coprime_stride(groups[0])
        if self.profile:
            timed(self.ctx, self.timings, name, lambda: program.run(*groups))
        else:
            program.run(*groups)

    def run(self, depth: moderngl.Texture, projection, normals: moderngl.Texture | None = None, *,
            linear_depth: bool | None = None) -> moderngl.Texture:
        """Compute visibility into :attr:`visibility` and return it (see LSAOPass.run)."""
        if self._sampler is None:
            raise RuntimeError(f"{type(self).__name__}.run() after release()")
        projection = Projection(projection)
        linear = self.check_depth(depth, linear_depth)
        self.check_normals(normals)
        self._check_extra(normals)
        self.timings = {}
        values = self.uniforms(projection)
        saved = glstate.snapshot()
        try:
            lin = self.shaders.compute("linearize.comp", LINEAR_DEPTH=int(linear))
            self._set(lin, values)
            self._sampler.use(1)
            depth.use(1)
            self._view_z.bind_to_storage_buffer(2)
            iw, ih = self.input_size
            self._stage("linearize", lin, ((iw + 7) // 8, (ih + 7) // 8))
            self.ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
            self._compute(values, normals)
            # The app samples or reads the result next.
            self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT
                                    | moderngl.TEXTURE_UPDATE_BARRIER_BIT | moderngl.FRAMEBUFFER_BARRIER_BIT)
        finally:
            self._sampler.clear(1)
            glstate.restore(saved)
        if self.profile:
            self.timings["total"] = sum(self.timings.values())
        return self.visibility

    def _check_extra(self, normals) -> None:
        """Subclass hook for further input checks (before any GL call)."""

    @abc.abstractmethod
    def _compute(self, values: dict, normals) -> None:
        """Dispatch the method's own stages; the view z buffer is bound at 2."""

    def _bind_normals(self, program, normals) -> None:
        self._sampler.use(1)
        normals.use(1)
        if "u_normals_unorm" in program:
            program["u_normals_unorm"].value = int(normals.dtype == "f1")

    def _tile_groups(self) -> tuple:
        return (((self.size[0] + 7) // 8) * ((self.size[1] + 7) // 8),)

    def read(self) -> np.ndarray:
        """The visibility as a float32 (height, width) array, row 0 = bottom."""
        return np.frombuffer(self.visibility.read(), dtype=np.float32).reshape(self.size[1], self.size[0]).copy()
