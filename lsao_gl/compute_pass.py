"""What every screen-space AO pass shares: input checks, depth in (linearize), timing,
uniforms, the visibility texture out, and explicit lifetimes."""
from __future__ import annotations

import abc
import math
import time
import weakref

import moderngl
import numpy as np

from . import glstate
from .constants import IMAGE_UNITS, MAX_SIZE, STORAGE_BINDINGS, TEXTURE_UNITS, UNIFORM_BLOCKS
from .context import check_context
from .projection import Projection
from .segments import is_software_renderer
from .shaders import ShaderLibrary
from .uniform_block import FRAME

_NORMAL_DTYPES = ("f1", "f2", "f4")
MAX_DEPTH_SAMPLES = 16   # the samples of a multisampled depth input (resolved to the nearest)


GROUP_SIDE = 8   # local_size_x = local_size_y of the shaders that run one invocation per texel or cell


def grid_groups(size) -> tuple:
    """(x, y) workgroups of GROUP_SIDE x GROUP_SIDE invocations covering ``size`` = (width, height)."""
    return tuple((v + GROUP_SIDE - 1) // GROUP_SIDE for v in size)


def blocks_over(size, block) -> tuple:
    """(x, y) blocks of ``block`` = (bx, by) items covering ``size`` (a stage that takes a block
    of pixels or cells per invocation; the last ones partial)."""
    return tuple(-(-v // b) for v, b in zip(size, block))


def check_size(size) -> tuple:
    try:
        w, h = (int(v) for v in size)
        if any(int(v) != v for v in size):
            raise ValueError
    except (TypeError, ValueError):
        raise TypeError(f"size must be (width, height) integers, got {size!r}") from None
    if w < 1 or h < 1 or max(w, h) > MAX_SIZE:
        raise ValueError(f"size must be between 1x1 and {MAX_SIZE}x{MAX_SIZE}, got {w}x{h}")
    return w, h


def check_input_size(size: tuple, guard_band: int) -> tuple:
    """The depth input's size, ``size`` plus ``guard_band`` texels on each side; refused in one
    line naming both when it exceeds MAX_SIZE (checked before any GL work: the pass and
    ``ambient_obscurance`` say the same)."""
    w, h = size
    iw, ih = w + 2 * guard_band, h + 2 * guard_band
    if max(iw, ih) > MAX_SIZE:
        room = (MAX_SIZE - max(w, h)) // 2
        raise ValueError(f"the depth input, size {w}x{h} plus guard_band {guard_band} on each side, is {iw}x{ih}: "
                         f"beyond {MAX_SIZE} texels per side (guard_band at most {max(room, 0)} at this size)")
    return iw, ih


def check_window_depth(depth: np.ndarray) -> None:
    """Window depth lies in [0, 1]; a finite value outside it means the input holds something
    else (most often linear view depth), which would otherwise all be taken as sky."""
    finite = depth[np.isfinite(depth)]
    if finite.size:
        check_window_depth_range(float(finite.min()), float(finite.max()))


def check_window_depth_range(low: float, high: float) -> None:
    """Raise the one-line ValueError of :func:`check_window_depth` for finite values in [low, high]."""
    if low < 0.0 or high > 1.0:
        raise ValueError(f"depth holds values in [{low:.6g}, {high:.6g}], outside window "
                         f"depth's [0, 1]: pass linear_depth=True if it is linear view depth")


# Window-depth range checks remembered per pass: a float texture's values are checked on the
# first run that reads it as window depth, never per frame; this many textures are remembered.
CHECKED_DEPTH_TEXTURES = 32


def coprime_stride(n: int) -> int:
    """A stride coprime with n, so that i -> i * stride mod n scrambles 0..n-1 bijectively:
    near n / golden ratio, but small enough that (n - 1) * stride fits the shader's 32-bit
    unsigned product (a wrapped product would skip groups and leave their pixels unwritten)."""
    stride = max(1, min(int(n * 0.6180339887), (2**32 - 1) // max(n - 1, 1)))
    while stride > 1 and math.gcd(stride, n) != 1:
        stride -= 1
    return stride


def fold_groups(count: int, limits) -> tuple:
    """A 1-D count of workgroups as an (x, y, 1) grid within the context's per-dimension
    limits (GL_MAX_COMPUTE_WORK_GROUP_COUNT); shaders read the flat index y * x_count + x and
    skip the padding of the last row."""
    x = max(1, min(count, int(limits[0])))
    y = -(-count // x)
    if y > int(limits[1]):
        raise ValueError(f"{count} workgroups exceed this context's limit of {limits[0]} x {limits[1]}")
    return x, y, 1


def timer_kind(ctx: moderngl.Context) -> str:
    """``"gpu"`` (timer queries) or ``"cpu"`` (perf_counter around the work + finish): on
    software renderers queries mean nothing, compute running synchronously in the dispatch."""
    return "cpu" if is_software_renderer(ctx.info) else "gpu"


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
    """Base of the AO passes. Subclasses allocate in :meth:`_build` (appending to
    ``_objects``, which :meth:`release` frees), provide ``radius`` and ``depth_tolerance``
    (view units, relative), and compute in :meth:`_compute` after the depth is linearized.
    ``strength`` (the output's exponent, Frame block) is 1 unless a subclass applies one."""

    radius: float
    depth_tolerance: float
    strength: float = 1.0
    _view_z_fed = False      # see feed_view_z

    def __init__(self, ctx: moderngl.Context, size, guard_band: int, shaders: ShaderLibrary | None) -> None:
        check_context(ctx)
        self.size = check_size(size)
        check_input_size(self.size, guard_band)     # before any GL work
        self.guard_band = guard_band
        self.ctx = ctx
        self._own_shaders = shaders is None
        self.shaders = shaders if shaders is not None else ShaderLibrary(ctx)
        self.profile = False
        self.timings: dict = {}
        """Milliseconds per stage of the last run when :attr:`profile` is set."""
        self.dispatches: dict = {}
        """Shader invocations per stage of the last run (workgroups the stage needs x their size)."""
        self._group_limits = ctx.info["GL_MAX_COMPUTE_WORK_GROUP_COUNT"]
        self._released = False
        self._stale = "no run() yet"   # why read() has no result (None: the last run's result is current)
        self._checked_depths: dict = {}   # see _depth_range_checked
        self._objects: list = []
        with glstate.kept_bindings(ctx):   # moderngl binds what it creates on its own unit and buffer target
            self._sampler = ctx.sampler(filter=(moderngl.NEAREST, moderngl.NEAREST), compare_func="",
                                        repeat_x=False, repeat_y=False)
            self._allocate()

    # ---- lifetime ------------------------------------------------------------------------

    def _allocate(self, visibility: moderngl.Texture | None = None) -> None:
        """Allocate for the current size and settings; ``visibility``: the output texture to
        keep (the app may hold it), of this size."""
        self.input_size = check_input_size(self.size, self.guard_band)
        # core/view.glsl; None: the stages linearize the app's depth where they read it
        needed = self._linearizes() or self._view_z_fed
        self._view_z = self.ctx.texture(self.input_size, 1, dtype="f4") if needed else None
        if visibility is None:
            visibility = self.ctx.texture(self.size, 1, dtype="f4")
            visibility.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.visibility = visibility
        self._frame_block = self.ctx.buffer(reserve=FRAME.size)
        self._objects = [obj for obj in (self._view_z, self.visibility, self._frame_block) if obj is not None]
        self._build()

    def _linearizes(self) -> bool:
        """Whether a run starts with the linearize stage into the view z image (subclass hook):
        worth it where the stages read a texel's depth many times (a sweep: a line sample reads
        up to 5); a pass whose full-resolution stages read it about once (a reduced resolution's
        downsample and upsample) linearizes it where they read it instead."""
        return True

    def feed_view_z(self) -> None:
        """Another pass writes this one's view z image before its stages run (a reduced pass's
        by the downsample, lsao_gl.reduced): it keeps the image whether or not it linearizes."""
        self._view_z_fed = True
        if self._view_z is None:
            with glstate.kept_bindings(self.ctx):
                self._view_z = self.ctx.texture(self.input_size, 1, dtype="f4")
            self._objects.append(self._view_z)

    def _view_z_defines(self) -> dict:
        """The compile-time switches of a stage that reads this pass's view z (core/view.glsl
        fetch_z): the view z image, or the app's depth bound for the run, linearized."""
        return {} if self._view_z is not None else dict(VIEW_Z_FROM_DEPTH=1, **self._depth_switch)

    def _build(self) -> None:
        """Subclass hook: allocate what depends on size and settings (append to _objects)."""

    def _reallocate(self) -> None:
        """Free and allocate again for the current size and settings. The visibility texture
        is kept where its size allows, so that one the app holds (run's return) stays valid."""
        keep = self.visibility if self.visibility.size == self.size else None
        with glstate.kept_bindings(self.ctx):
            for obj in self._objects:
                if obj is not keep:
                    obj.release()
            self._objects = []
            self._allocate(keep)

    def _check_alive(self, method: str) -> None:
        if self._released:
            raise RuntimeError(f"{type(self).__name__}.{method}() after release()")

    def resize(self, size) -> None:
        """Reallocate for a new output size (the app's window was resized). A new size makes
        a new :attr:`visibility` texture (the old one is released): take run()'s return again."""
        self._check_alive("resize")
        size = check_size(size)
        if size != self.size:
            check_input_size(size, self.guard_band)   # before anything is freed
            self.size = size
            self._stale = "resize() reallocated the output"
            self._reallocate()

    def allocated_bytes(self) -> dict:
        """GPU memory this pass holds now, in bytes, per object it created (buffers at their
        size, textures at width x height x channels x channel bytes, mip levels included)."""
        names = {id(v): k.lstrip("_") for k, v in vars(self).items() if isinstance(v, (moderngl.Buffer, moderngl.Texture))}
        sizes: dict = {}
        for i, obj in enumerate(self._objects):
            if isinstance(obj, moderngl.Buffer):
                size = obj.size
            elif isinstance(obj, moderngl.Texture):
                item = 4 if obj.depth else {"f1": 1, "f2": 2, "f4": 4, "u1": 1, "u2": 2, "u4": 4, "i1": 1, "i2": 2,
                                           "i4": 4}[obj.dtype]
                size = obj.width * obj.height * obj.components * item * max(1, obj.samples)
                size = size * 4 // 3 if self._mipmapped(obj) else size
            else:
                continue
            sizes[names.get(id(obj), f"{type(obj).__name__.lower()} {i}")] = size
        return sizes

    def _mipmapped(self, texture) -> bool:
        """Whether ``texture`` holds a full mip chain (subclass hook; about 4/3 of its level 0)."""
        return False

    def release(self) -> None:
        """Free everything this pass created (never the app's objects). Idempotent; every
        other method raises RuntimeError afterwards."""
        with glstate.kept_bindings(self.ctx):
            for obj in self._objects:
                obj.release()
            self._objects = []
            if self._sampler is not None:
                self._sampler.release()
                self._sampler = None
            if self._own_shaders:
                self.shaders.release()
        self._released = True
        self._checked_depths.clear()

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
        if depth.samples and (depth.samples & (depth.samples - 1) or depth.samples > MAX_DEPTH_SAMPLES):
            raise ValueError(f"a multisampled depth input must have 2, 4, 8 or 16 samples, got {depth.samples}")
        if depth.size != self.input_size:
            raise ValueError(f"depth is {depth.size[0]}x{depth.size[1]}, expected {self.input_size[0]}x"
                             f"{self.input_size[1]} (output {self.size[0]}x{self.size[1]} plus a guard band "
                             f"of {self.guard_band} on each side)")
        if depth.depth:
            if linear_depth:
                raise ValueError("a depth texture holds window depth: linear_depth=True does not apply")
            return False
        if depth.components != 1 or depth.dtype not in ("f2", "f4"):
            raise ValueError(f"depth must be a depth texture or a 1-channel float texture (f4), got "
                             f"{depth.components} channel(s) of {depth.dtype}")
        if depth.dtype == "f2":
            # 11 significant bits make an open plane a staircase whose steps occlude (V 0.98 on a
            # floor, 0.94 at strength 8, where f4 gives 0.99999): refused rather than darkened.
            raise ValueError("depth in a half-float (f2, R16F) texture is too coarse (11 bits: open planes darken "
                             "by up to 2 %): give the pass an f4 (R32F) or a depth texture")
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

    def frame_values(self, projection: Projection) -> dict:
        """The fields of the ``Frame`` uniform block (lsao_gl.uniform_block.FRAME)."""
        return dict(projection.uniforms(), u_input_size=self.input_size, u_output_size=self.size,
                    u_guard=self.guard_band, u_far_depth=projection.far_depth, u_radius=self.radius,
                    u_depth_tolerance=self.depth_tolerance, u_strength=self.strength)

    @staticmethod
    def _set(program, values: dict) -> None:
        """Set a program's own uniforms; a name the program does not have is an error (a typo
        on either side, or a value the compiler found unused)."""
        for name, value in values.items():
            if name not in program:
                raise KeyError(f"the program has no uniform {name!r} (typo, or unused in this variant?)")
            program[name].value = value

    @property
    def timer(self) -> str:
        """How :attr:`timings` are measured: see :func:`timer_kind`."""
        return timer_kind(self.ctx)

    def _stage(self, name: str, program, groups) -> None:
        """Dispatch ``groups`` workgroups: an (x, y) grid, or a 1-D count that the shader visits
        in scrambled order (core/view.glsl ``scrambled_group``), folded to fit the limits."""
        local = self.shaders.local_size(program)
        needed = math.prod(groups)
        if len(groups) == 1:
            program["u_group_count"].value = groups[0]
            program["u_group_stride"].value = coprime_stride(groups[0])
            grid = fold_groups(groups[0], self._group_limits)
        else:
            grid = tuple(groups) + (1,) * (3 - len(groups))
            if any(g > int(limit) for g, limit in zip(grid, self._group_limits)):
                raise ValueError(f"stage {name}: {grid} workgroups exceed this context's limits {self._group_limits}")
        # a stage run more than once in a run (once per band of records) adds up
        self.dispatches[name] = self.dispatches.get(name, 0) + needed * math.prod(local)
        if self.profile:
            once: dict = {}
            timed(self.ctx, once, name, lambda: program.run(*grid))
            self.timings[name] = self.timings.get(name, 0.0) + once[name]
        else:
            program.run(*grid)

    def run(self, depth: moderngl.Texture, projection, normals: moderngl.Texture | None = None, *,
            linear_depth: bool | None = None) -> moderngl.Texture:
        """Compute visibility into :attr:`visibility` and return it (see LSAOPass.run)."""
        self._check_alive("run")
        projection = Projection(projection)
        self._projection = projection     # this run's (a reduced pass's frame is derived from it)
        linear = self.check_depth(depth, linear_depth)
        self.check_normals(normals)
        self._check_extra(normals)
        self.timings, self.dispatches = {}, {}
        self._stale = "the last run() failed"
        saved = glstate.snapshot(texture_units=(*TEXTURE_UNITS.values(), self.ctx.default_texture_unit))
        try:
            self._frame_block.write(FRAME.pack(self.frame_values(projection)))
            self._frame_block.bind_to_uniform_block(UNIFORM_BLOCKS["FRAME"])
            self._depth_switch = dict(LINEAR_DEPTH=int(linear), SAMPLES=depth.samples)
            self._sampler.use(TEXTURE_UNITS["DEPTH"])
            depth.use(TEXTURE_UNITS["DEPTH"])
            if not linear and not depth.depth and not self._depth_range_checked(depth):
                self._check_window_depth_texture(depth)
            if self._view_z is not None:
                lin = self.shaders.compute("core/linearize.comp", **self._depth_switch)
                self._view_z.bind_to_image(IMAGE_UNITS["VIEW_Z"], read=True, write=True)
                self._stage("linearize", lin, grid_groups(self.input_size))
                self.ctx.memory_barrier(moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT)
            self._compute(normals)
            # The app samples or reads the result next.
            self.ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT | moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT
                                    | moderngl.TEXTURE_UPDATE_BARRIER_BIT | moderngl.FRAMEBUFFER_BARRIER_BIT)
        finally:
            self._sampler.clear(TEXTURE_UNITS["INPUT"])
            self._sampler.clear(TEXTURE_UNITS["DEPTH"])
            glstate.restore(saved)
        self._stale = None
        if self.profile:
            self.timings["total"] = sum(self.timings.values())
        return self.visibility

    def _depth_key(self, depth: moderngl.Texture) -> tuple:
        return depth.glo, depth.size, depth.samples, depth.dtype

    def _depth_range_checked(self, depth: moderngl.Texture, mark: bool = False) -> bool:
        """Whether ``depth`` (as window depth) was range-checked by this pass before; ``mark``:
        remember it as checked. Keyed by its GL name, size, samples and type. A GL name is
        reused once its texture is released, so an entry counts only while the object that it
        was made for is this one, or is alive and unreleased (another wrapper of the same GL
        texture: ``ctx.external_texture``), or was collected without freeing its name (moderngl
        frees on collection only in gc_mode "auto")."""
        key = self._depth_key(depth)
        if mark:
            self._checked_depths.pop(key[0], None)
            self._checked_depths[key[0]] = (key, weakref.ref(depth))
            while len(self._checked_depths) > CHECKED_DEPTH_TEXTURES:
                self._checked_depths.pop(next(iter(self._checked_depths)))
            return True
        entry = self._checked_depths.get(key[0])
        if entry is None or entry[0] != key:
            return False
        seen = entry[1]()
        if seen is None:
            return self.ctx.gc_mode != "auto"
        return seen is depth or glstate.alive(seen)

    def _check_window_depth_texture(self, depth: moderngl.Texture) -> None:
        """A float colour texture (R16F / R32F, single- or multisampled, bound on the input
        unit) said to hold window depth is range-checked once, on the first run that reads it,
        not every frame: a small stage reduces its finite samples to their minimum and maximum
        (8 bytes read back). A depth format (also behind ``ctx.external_texture``) holds window
        depth by construction."""
        if glstate.bound_texture_format(multisampled=bool(depth.samples)) in (glstate.R16F, glstate.R32F):
            program = self.shaders.compute("core/depth_range.comp", SAMPLES=depth.samples)
            keys = self.ctx.buffer(np.array([0xFFFFFFFF, 0], np.uint32).tobytes())
            try:
                keys.bind_to_storage_buffer(STORAGE_BINDINGS["AUX"])
                program["u_size"].value = depth.size
                program.run(*grid_groups(depth.size))
                self.ctx.memory_barrier(moderngl.BUFFER_UPDATE_BARRIER_BIT)
                low, high = np.frombuffer(keys.read(), np.uint32)
            finally:
                keys.release()
            if high >= low:     # some sample was finite
                check_window_depth_range(*(float(from_order_key(k)) for k in (low, high)))
        self._depth_range_checked(depth, mark=True)

    def _check_extra(self, normals) -> None:
        """Subclass hook for further input checks (before any GL call)."""

    @abc.abstractmethod
    def _compute(self, normals) -> None:
        """Dispatch the method's own stages; the view z image and the Frame block are bound."""

    def _bind_normals(self, program, normals) -> None:
        self._sampler.use(TEXTURE_UNITS["INPUT"])
        normals.use(TEXTURE_UNITS["INPUT"])
        self._set(program, {"u_normals_unorm": int(normals.dtype == "f1")})

    def _bind_output(self) -> None:
        self.visibility.bind_to_image(IMAGE_UNITS["OUTPUT"], read=False, write=True)

    def _pixel_groups(self) -> tuple:
        """8 x 8 workgroups over the output, in grid order: the per-pixel stages' work is even
        (a sky pixel only stores), and the scrambled order's per-invocation integer divisions cost
        llvmpipe more than it balances there (a third of the upsample's time)."""
        return grid_groups(self.size)

    def _tile_groups(self) -> tuple:
        return (math.prod(grid_groups(self.size)),)

    def read(self) -> np.ndarray:
        """The visibility of the last run as a float32 (height, width) array, row 0 = bottom.
        RuntimeError when no result stands for the current size and settings: before the first
        run, after a resize, after an update that changed a setting, after a failed run."""
        self._check_alive("read")
        if self._stale is not None:
            raise RuntimeError(f"run() first: {self._stale}")
        with glstate.kept_bindings(self.ctx):
            data = self.visibility.read()
        return np.frombuffer(data, dtype=np.float32).reshape(self.size[1], self.size[0]).copy()


def from_order_key(key: int) -> np.float32:
    """The float32 of core/depth_range.comp's order-preserving uint key (see order_key there)."""
    key = int(key)
    bits = key & 0x7FFFFFFF if key & 0x80000000 else ~key & 0xFFFFFFFF
    return np.array([bits], np.uint32).view(np.float32)[0]
