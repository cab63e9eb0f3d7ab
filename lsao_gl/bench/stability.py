"""``lsao bench stability``: frame-to-frame change while the camera moves one pixel per frame
over a static scene (an orthographic camera translating by exactly one pixel width, so frame
t+1's pixel (x, y) shows frame t's (x + 1, y)). Flicker users see is this change."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..testing import analytic
from .baselines import GTAOPass, HBAOPass
from .tables import machine_description, markdown_table, publish
from ..context import create_context
from ..lsao_pass import LSAOPass
from ..projection import orthographic

METHODS = {"LSAO default (K=8, 2x2 interleaved sets)": (LSAOPass, {}),
           "LSAO K=16, one set (interleave=1)": (LSAOPass, dict(directions=16, interleave=1)),
           "HBAO 2008 8x8 (per-pixel random rotation)": (HBAOPass, dict(directions=8, steps=8)),
           "GTAO one horizon 4x8 (per-pixel random rotation)": (GTAOPass, dict(slices=4, steps=8))}


def moving_frames(size=(96, 72), frames: int = 6):
    """Ray-cast frames of the analytic demo scene, the camera moving one pixel right per frame."""
    w, h = size
    half = 2.2
    proj = orthographic(half, w / h, 0.1, 40)
    pixel = 2.0 * half * (w / h) / w
    scene = analytic.demo_scene()
    out = []
    for i in range(frames):
        view = analytic.look_at((i * pixel, 3.0, 4.0), (i * pixel, 0.4, -2.0))
        out.append(scene.render(analytic.Camera(view, proj), size))
    return out, proj


def frame_to_frame_change(ctx, cls, frames, proj, radius: float = 0.5, **settings) -> dict:
    """Mean and 99th percentile of |V_(t+1)(x, y) - V_t(x + 1, y)| over static, non-sky pixels."""
    h, w = frames[0].depth.shape
    results = []
    with cls(ctx, (w, h), radius=radius, **settings) as p:
        for f in frames:
            d = ctx.texture((w, h), 1, f.depth.tobytes(), dtype="f4")
            n = ctx.texture((w, h), 3, f.normals.tobytes(), dtype="f4")
            p.run(d, proj, n, linear_depth=False)
            results.append(p.read())
            d.release()
            n.release()
    changes = []
    for (a, fa), (b, fb) in zip(zip(results, frames), zip(results[1:], frames[1:])):
        same = (fa.object_id[:, 1:] >= 0) & (fa.object_id[:, 1:] == fb.object_id[:, :-1])
        changes.append(np.abs(b[:, :-1] - a[:, 1:])[same])
    c = np.concatenate(changes)
    return {"mean": float(c.mean()), "p99": float(np.percentile(c, 99)), "max": float(c.max())}


def run_stability(out: Path | None = None) -> int:
    ctx = create_context()
    frames, proj = moving_frames()
    rows = []
    for name, (cls, settings) in METHODS.items():
        r = frame_to_frame_change(ctx, cls, frames, proj, **settings)
        rows.append([name, f"{r['mean']:.4f}", f"{r['p99']:.4f}", f"{r['max']:.3f}"])
    text = "\n".join([
        "# Temporal stability", "",
        f"Machine: {machine_description(ctx)}.",
        "The analytic demo scene (floor, wall, box, sphere, pillar) at 96x72, an orthographic camera moving one "
        f"pixel per frame for {len(frames)} frames, inverse-square falloff, radius 0.5, normals given. Change = "
        "|V(t+1)(x, y) - V(t)(x + 1, y)| over static surfaces (the same object in both frames).", "",
        *markdown_table(["method", "mean change", "99th percentile", "max"], rows), "",
        "LSAO's lines are fixed to the screen, so the scene slides under them; what changes is where each surface "
        "is sampled. HBAO and GTAO rotate their directions per pixel (a fixed hash of the pixel), so the noise "
        "pattern moves against the scene: the flicker a temporal filter normally hides.", ""])
    publish(text, out)
    return 0
