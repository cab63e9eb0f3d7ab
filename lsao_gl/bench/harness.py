"""The accuracy harness: one G-buffer per scene and camera, every method timed on it (the
median of N interleaved rounds after a warm-up) and its visibility read back, the screen-space reference on the
same inputs, and the ray-traced hits on the real triangles."""
from __future__ import annotations

import statistics
from dataclasses import dataclass

import numpy as np

from ..projection import Projection
from ..render.gbuffer import GBuffer, SceneBuffers
from ..shaders import ShaderLibrary
from .baselines import RayMarchReference

REFERENCE_RAYS = dict(azimuths=32, elevations=16, steps=96)


@dataclass
class Frame:
    """One view of a scene as every method sees it."""
    depth: object          # R32F linear view depth texture (guard band included)
    normals: object        # RGB32F view-space normals
    projection: np.ndarray
    mask: np.ndarray       # non-sky output pixels (H, W)
    world_p: np.ndarray    # (P, 3) output pixels, NaN for sky
    world_n: np.ndarray
    triangles: np.ndarray  # (T, 3, 3) world space
    radius: float          # the scene's radius R (view units = world units)

    def release(self) -> None:
        self.depth.release()
        self.normals.release()


class Harness:
    def __init__(self, ctx, size, guard: int, repeats: int) -> None:
        self.ctx, self.size, self.guard, self.repeats = ctx, tuple(size), guard, repeats
        self.shaders = ShaderLibrary(ctx)     # one compile per variant for the whole report

    def release(self) -> None:
        self.shaders.release()

    def frame(self, scene, camera) -> Frame:
        ctx, (w, h), g = self.ctx, self.size, self.guard
        gb = GBuffer(ctx, self.size, g)
        buffers = SceneBuffers(ctx, scene)
        proj = camera.projection(w / h)
        view = camera.view()
        gb.render(buffers, view, proj, albedo=False)
        buffers.release()
        lin = np.frombuffer(gb.view_depth.read(), np.float32).reshape(h + 2 * g, w + 2 * g)
        nrm = np.frombuffer(gb.normals.read(), np.float16).reshape(h + 2 * g, w + 2 * g, 4)[..., :3].astype(np.float64)
        depth = ctx.texture(gb.input_size, 1, lin.tobytes(), dtype="f4")
        normals = ctx.texture(gb.input_size, 3, np.ascontiguousarray(nrm, np.float32).tobytes(), dtype="f4")
        wide = gb.projection(proj)
        gb.release()
        inner = lin[g:g + h, g:g + w].astype(np.float64)
        mask = inner > 0
        ty, tx = np.mgrid[g:g + h, g:g + w]
        p_view = Projection(wide).view_position(tx, ty, -inner, (w + 2 * g, h + 2 * g))
        inv = np.linalg.inv(view)
        world_p = p_view.reshape(-1, 3) @ inv[:3, :3].T + inv[:3, 3]
        world_p[~mask.ravel()] = np.nan
        world_n = nrm[g:g + h, g:g + w].reshape(-1, 3) @ inv[:3, :3].T
        return Frame(depth, normals, wide, mask, world_p, world_n, scene.positions.reshape(-1, 3, 3),
                     scene.default_radius)

    def visibility(self, cls, frame: Frame, **settings) -> np.ndarray:
        """The visibility of one run of a pass class on a frame (a pass's output does not depend
        on the runs before it); time it with :meth:`open` and :meth:`times`."""
        radius = settings.pop("radius", frame.radius)
        with cls(self.ctx, self.size, guard_band=self.guard, radius=radius, shaders=self.shaders, **settings) as p:
            p.run(frame.depth, frame.projection, frame.normals, linear_depth=True)
            return p.read()

    def open(self, cls, frame: Frame, **settings):
        """A pass of ``cls`` for this frame (the caller releases it), warmed up by one run.
        ``radius_scale`` sets the radius relative to the scene's."""
        radius = settings.pop("radius", frame.radius * settings.pop("radius_scale", 1.0))
        p = cls(self.ctx, self.size, guard_band=self.guard, radius=radius, shaders=self.shaders, **settings)
        p.profile = True
        self.once(p, frame)
        return p

    @staticmethod
    def once(p, frame: Frame) -> float:
        """One run of an open pass on the frame; its whole-pass time in ms."""
        p.run(frame.depth, frame.projection, frame.normals, linear_depth=True)
        return p.timings["total"]

    def times(self, passes, frame: Frame) -> list:
        """The median of ``repeats`` rounds for each pass, the rounds interleaving the passes so
        that a burst of load on the shared machine slows all of them, not one (and a round that
        ran fast for all of them does not decide: the fastest round is such a lucky one)."""
        rounds: list = [[] for _ in passes]
        for _ in range(self.repeats):
            for i, p in enumerate(passes):
                rounds[i].append(self.once(p, frame))
        return [statistics.median_low(r) for r in rounds]

    def screen_space_reference(self, frame: Frame, *, falloff: str = "inverse_square", radius: float | None = None,
                               seed: int = 0, **rays) -> np.ndarray:
        """The depth buffer's own truth: cosine-weighted rays marched through it (a height field
        of infinite thickness), 16 R reach for the inverse-square falloff, R for the quadratic."""
        with RayMarchReference(self.ctx, self.size, guard_band=self.guard, radius=radius or frame.radius,
                               falloff=falloff, seed=seed, shaders=self.shaders, **{**REFERENCE_RAYS, **rays}) as ref:
            ref.run(frame.depth, frame.projection, frame.normals, linear_depth=True)
            return ref.read()
