"""A frame: G-buffer -> (LSAO) -> composite, running only the stages the display mode needs.

Display modes: ``lit`` (ambient x AO + a directional light), ``lit_no_ao`` (the same without
AO: no AO pass runs), ``ao`` (visibility only: no albedo, no lighting, and no normal target when
the pass runs depth only), ``depth``, ``normals``, ``split`` (left half without AO, right half
with it), and the pass's lighting outputs, each asked of the pass only in its own mode:
``bent_normals`` (the bent normal as a colour, as ``normals`` shows the normal),
``multi_bounce`` (``lit`` with the multi-bounce visibility of the G-buffer's albedo) and
``specular_occlusion`` (grey, at roughness :data:`SPECULAR_ROUGHNESS`).
"""
from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from ..accumulation import Accumulation
from ..compute_pass import timed
from .gbuffer import GBuffer, SceneBuffers
from ..glstate import kept_framebuffer
from ..lsao_pass import LSAOPass
from ..projection import Projection
from ..settings import Settings, make_settings
from ..shaders import ShaderLibrary

MODES = ("lit", "lit_no_ao", "ao", "depth", "normals", "split", "bent_normals", "multi_bounce", "specular_occlusion")
COLOUR_MODES = ("lit", "lit_no_ao", "split", "multi_bounce")   # radiance; the others show data
# The pass outputs (Settings fields of the same name) that a mode shows; no other mode asks for them.
OUTPUT_MODES = ("bent_normals", "multi_bounce", "specular_occlusion")
SPECULAR_ROUGHNESS = 0.5
_MODE_INDEX = {m: i for i, m in enumerate(MODES)}
LIGHT_DIRECTION = np.array([0.45, 0.8, 0.4])   # world space, toward the light


@dataclass(frozen=True)
class Stages:
    """What a frame needs: the AO pass, and which G-buffer targets."""
    ao: bool
    normals: bool
    albedo: bool


def stages_for(mode: str, use_normals: bool) -> Stages:
    if mode not in _MODE_INDEX:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    ao = mode in ("lit", "ao", "split") or mode in OUTPUT_MODES
    lit = mode in ("lit", "lit_no_ao", "split", "multi_bounce")
    return Stages(ao=ao, normals=lit or mode == "normals" or (ao and use_normals), albedo=lit)


class Renderer:
    """Renders a :class:`~lsao_gl.scene.Scene` with AO into a framebuffer.

    ``timings`` holds per-stage milliseconds of the last frame (``gbuffer``, ``ao``,
    ``composite``) when ``profile`` is set; ``timer`` says how they were measured.
    """

    def __init__(self, ctx: moderngl.Context, scene, size, *, settings: Settings | None = None,
                 use_normals: bool = True, **overrides) -> None:
        self.ctx = ctx
        self.settings = make_settings(settings, **overrides)
        self.use_normals = use_normals
        self.shaders = ShaderLibrary(ctx)
        self.size = tuple(size)
        self.buffers = SceneBuffers(ctx, scene)
        self.profile = False
        self.timings: dict = {}
        self.last_stages: Stages | None = None
        self._composite_vaos: dict = {}
        self._target_objects: tuple = ()      # the renderer's own colour target, made on first use
        self._target_size = None
        self._build()

    def _build(self) -> None:
        self.gbuffer = GBuffer(self.ctx, self.size, self.settings.guard_band, shaders=self.shaders)
        self.ao = LSAOPass(self.ctx, self.size, settings=self.settings, shaders=self.shaders)
        self.accumulation = Accumulation(self.ctx, self.size, shaders=self.shaders)
        """The mean V of a still view's frames (``render(..., frame=n)``)."""

    def _free(self) -> None:
        self.gbuffer.release()
        self.ao.release()
        self.accumulation.release()

    @property
    def timer(self) -> str:
        return self.ao.timer

    def resize(self, size) -> None:
        size = tuple(int(v) for v in size)
        if size != self.size:
            self.size = size
            self._free()
            self._build()

    def update(self, use_normals: bool | None = None, **overrides) -> None:
        if use_normals is not None:
            self.use_normals = use_normals
        if not overrides:
            return
        new = self.settings.replace(**overrides)
        if new.guard_band != self.settings.guard_band:
            self.settings = new
            self._free()
            self._build()
        else:
            self.settings = new
            self.ao.update(**overrides)

    def set_scene(self, scene) -> None:
        old = self.buffers
        self.buffers = SceneBuffers(self.ctx, scene)
        self._composite_vaos.clear()
        old.release()

    def _timed(self, name, fn):
        return timed(self.ctx, self.timings, name, fn) if self.profile else fn()

    def render(self, camera, mode: str = "lit", target: moderngl.Framebuffer | None = None,
               viewport: tuple | None = None, srgb: bool | None = None, progress=None, frame: int | None = None) -> None:
        """Draw one frame of ``camera`` (a :class:`~lsao_gl.render.Camera`) into ``target``
        (default: the renderer's own float colour target, see :meth:`read`).

        ``srgb``: whether colour modes write sRGB-encoded values rather than linear radiance.
        Default: linear into the own float target, sRGB-encoded into a given ``target`` (a
        window or another 8-bit, display-referred framebuffer). Debug views (``ao``,
        ``depth``, ``normals``) write their values as they are either way. ``progress(stage)``,
        if given, is called before each stage that runs."""
        stages = stages_for(mode, self.use_normals)
        if mode in ("bent_normals", "specular_occlusion") and self.settings.estimator != "cosine":
            raise ValueError(f"the {mode} view needs estimator='cosine', got {self.settings.estimator!r}")
        self.last_stages = stages
        step = progress or (lambda name: None)
        self.timings = {}
        w, h = self.size
        view = camera.view()
        projection = camera.projection(w / h)
        step("G-buffer")
        self._timed("gbuffer", lambda: self.gbuffer.render(self.buffers, view, projection,
                                                           normals=stages.normals, albedo=stages.albedo))
        if stages.ao:
            normals = self.gbuffer.normals if self.use_normals else None
            self._ask_outputs(mode)
            s = self.ao.settings
            extra = dict(albedo=self.gbuffer.albedo if s.multi_bounce else None,
                         roughness=SPECULAR_ROUGHNESS if s.specular_occlusion else None)
            self.ao.profile = self.profile
            step("AO pass")
            self._timed("ao", lambda: self.ao.run(self.gbuffer.view_depth, self.gbuffer.projection(projection),
                                                  normals, linear_depth=True, frame=frame, **extra))
            if frame is not None:
                if frame == 0:
                    self.accumulation.reset()
                self.accumulation.add(self.ao.visibility)
        if srgb is None:
            srgb = target is not None
        if target is None:
            target = self._own_target()
        step("composite")
        shown = self.accumulation.mean if stages.ao and frame is not None else self.ao.visibility
        self._timed("composite", lambda: self._composite(mode, view, projection, target, viewport, srgb, shown))
        if self.profile:
            self.timings["total"] = sum(v for k, v in self.timings.items())

    def _ask_outputs(self, mode: str) -> None:
        """The pass computes an optional output when the settings ask for it or the mode
        shows it (and multi-bounce only where the G-buffer's albedo is drawn); the bent-normal
        and specular-occlusion views at full resolution."""
        wanted = {name: (getattr(self.settings, name) or mode == name) for name in OUTPUT_MODES}
        wanted["multi_bounce"] = mode == "multi_bounce"
        # the bent-normal and specular views run the pass at full resolution (the upsample
        # carries V only); every other view at the settings' own
        full = wanted["bent_normals"] or wanted["specular_occlusion"]
        wanted["resolution"] = 1.0 if full else self.settings.resolution
        if any(getattr(self.ao.settings, k) != v for k, v in wanted.items()):
            self.ao.update(**wanted)

    def _own_target(self) -> moderngl.Framebuffer:
        if self._target_size != self.size:
            for obj in self._target_objects:
                obj.release()
            self._colour = self.ctx.texture(self.size, 4, dtype="f4")   # linear radiance, unquantised
            self._target = self.ctx.framebuffer([self._colour])
            self._target_objects = (self._target, self._colour)
            self._target_size = self.size
        return self._target

    def _composite(self, mode, view, projection, target, viewport, srgb, visibility) -> None:
        encode = int(srgb and mode in COLOUR_MODES)
        program = self.shaders.program("render/fullscreen.vert", "render/composite.frag", MODE=_MODE_INDEX[mode],
                                       ENCODE_SRGB=encode)
        vao = self._composite_vaos.get((mode, encode))
        if vao is None:
            vao = self._composite_vaos[(mode, encode)] = self.ctx.vertex_array(program, [])
        proj = Projection(projection)
        light = view[:3, :3] @ (LIGHT_DIRECTION / np.linalg.norm(LIGHT_DIRECTION))
        x, y = (viewport or (0, 0, *self.size))[:2]
        values = {"u_guard": self.settings.guard_band, "u_origin": (x, y), "u_light_dir": tuple(light),
                  "u_proj_z": (proj.matrix[2, 2], proj.matrix[2, 3]), "u_proj_w": (proj.matrix[3, 2], proj.matrix[3, 3]),
                  "u_split": self.size[0] / 2.0, "u_far_depth": 1.0,
                  "u_clip": _clip_range(proj)}
        for name, value in values.items():
            if name in program:
                program[name].value = value
        with kept_framebuffer(self.ctx):
            target.use()
            target.viewport = viewport or (0, 0, *self.size)
            self.ao.sampler.use(0)
            self.gbuffer.depth.use(0)
            self.gbuffer.normals.use(1)
            self.gbuffer.albedo.use(2)
            visibility.use(3)
            shown = getattr(self.ao, mode, None) if mode in OUTPUT_MODES else None
            if shown is not None:
                self.ao.sampler.use(4)
                shown.use(4)
            vao.render(moderngl.TRIANGLES, vertices=3)
            self.ao.sampler.clear(0)
            if shown is not None:
                self.ao.sampler.clear(4)

    def read(self) -> np.ndarray:
        """The last frame drawn into the renderer's own target: float32 (H, W, 3), row 0 =
        bottom; linear radiance in colour modes (:data:`COLOUR_MODES`), the values themselves
        in debug views."""
        data = self._colour.read()
        return np.frombuffer(data, np.float32).reshape(self.size[1], self.size[0], 4)[..., :3].copy()

    def release(self) -> None:
        self._free()
        for obj in self._target_objects:
            obj.release()
        for vao in self._composite_vaos.values():
            vao.release()
        self.buffers.release()
        self.shaders.release()


def _clip_range(proj: Projection) -> tuple:
    """(near, far) view distances of the depth range, for the depth display."""
    near = -float(proj.view_z(np.array([0.0 if not proj.reversed_z else 1.0]))[0])
    far_d = np.array([0.999999 if not proj.reversed_z else 1e-6])
    far = -float(proj.view_z(far_d)[0])
    return near, far if np.isfinite(far) else near * 1e4
