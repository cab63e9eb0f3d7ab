"""``lsao bench lighting``: what the lighting options buy and cost. On the accuracy report's
scenes: the ray-traced error of V with and without the thickness prior, the bent normal's angle
to the ray-traced mean unoccluded direction, and each option's time (the median of interleaved
rounds, so bursts of load on a shared machine slow every variant alike)."""
from __future__ import annotations

import statistics

from pathlib import Path

import numpy as np

from ..context import create_context
from ..lsao_pass import LSAOPass
from ..settings import Settings
from .harness import Harness
from .references import cast_cosine_rays, falloff
from .report_scenes import report_scenes
from .tables import machine_description, markdown_table

THICKNESS_FACTORS = (0.25, 0.5, 1.0, 2.0)     # x R
DEFAULT_FACTOR = 0.5
RAYS = 256


def raytraced_lighting(triangles, positions, normals, radius: float, rays: int = RAYS, seed: int = 0,
                       chunk: int = 1 << 21):
    """(V, bent normals) of points (P, 3) with unit normals against the triangles, all in one
    space: V = 1 - mean F(t) and the bent normal normalize(mean (1 - F(t)) w) over ``rays``
    stratified cosine-weighted rays w (a miss within 16 R weighs 1). NaN positions: V = 1,
    bent = the normal."""
    positions, normals = np.asarray(positions, np.float64), np.asarray(normals, np.float64)
    v = np.ones(len(positions))
    bent = normals / np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-30)
    live = np.isfinite(positions).all(axis=1)
    p, n = positions[live], bent[live]
    reach = 16.0 * radius
    out_v, out_b = np.empty(len(p)), np.empty((len(p), 3))
    for part, w, t in cast_cosine_rays(triangles, p, n, rays, seed, chunk):
        hit = t <= reach
        f = np.where(hit, falloff(np.where(hit, t, 0.0), radius), 0.0)
        out_v[part] = 1.0 - f.mean(axis=1)
        b = np.sum((1.0 - f)[..., None] * w, axis=1)
        out_b[part] = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-30)
    v[live] = out_v
    bent[live] = out_b
    return np.clip(v, 0.0, 1.0), bent


def _timed_rounds(harness, frame, variants: dict, rounds: int) -> dict:
    """name -> (outputs of the last run, median total ms over ``rounds`` after a warm-up round),
    every variant run once per round."""
    passes = {name: LSAOPass(harness.ctx, harness.size, guard_band=harness.guard, radius=frame.radius, **kw)
              for name, (kw, _) in variants.items()}
    times, outputs = {name: [] for name in passes}, {}
    try:
        for i in range(rounds + 1):                 # the first round warms up (compiles)
            for name, ao in passes.items():
                ao.profile = True
                extra = variants[name][1](frame) if variants[name][1] else {}
                ao.run(frame.depth, frame.projection, frame.normals, linear_depth=True, **extra)
                if i:
                    times[name].append(ao.timings["total"])
        for name, ao in passes.items():
            h, w = harness.size[1], harness.size[0]
            outputs[name] = dict(v=ao.read(), bent=None if ao.bent_normals is None else
                                 np.frombuffer(ao.bent_normals.read(), np.float16).reshape(h, w, 4)[..., :3]
                                 .astype(np.float64), dispatches=dict(ao.dispatches), timings=dict(ao.timings))
    finally:
        for ao in passes.values():
            ao.release()
    return {name: (outputs[name], statistics.median(times[name])) for name in passes}


def _panels(path: Path, name: str, rt_v, default_v, thick_v, bent, rt_bent, mask) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colour = lambda b: np.where(mask[..., None], np.clip(b * 0.5 + 0.5, 0, 1), 0.0)
    panels = [("ray-traced V", rt_v, "gray", 1.0), ("V, default", default_v, "gray", 1.0),
              (f"V, thickness {DEFAULT_FACTOR:g} R", thick_v, "gray", 1.0),
              ("|V - V_rt|, default", np.abs(default_v - rt_v), "magma", 0.25),
              (f"|V - V_rt|, thickness {DEFAULT_FACTOR:g} R", np.abs(thick_v - rt_v), "magma", 0.25),
              ("bent normal", colour(bent), None, None), ("ray-traced bent normal", colour(rt_bent), None, None),
              ("bent normal's angle to ray-traced (0..20 deg)",
               np.where(mask, np.degrees(np.arccos(np.clip(np.sum(bent * rt_bent, -1), -1, 1))), 0.0), "magma", 20.0)]
    fig, axes = plt.subplots(2, 4, figsize=(13, 4.4))
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (title, img, cmap, vmax) in zip(axes.ravel(), panels):
        ax.imshow(img, cmap=cmap, vmin=0, vmax=vmax, origin="lower") if cmap else ax.imshow(img, origin="lower")
        ax.set_title(f"{name}: {title}" if title.startswith("ray-traced V") else title, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run_lighting(out: Path, size=(320, 180), repeats: int = 5, quick: bool = False) -> int:
    ctx = create_context()
    out = Path(out)
    images = out.parent / "images"
    images.mkdir(parents=True, exist_ok=True)
    guard = round(0.1 * min(size))
    harness = Harness(ctx, size, guard, 1)
    rounds = 1 if quick else repeats
    rays = 64 if quick else RAYS
    scenes = report_scenes()[:1] if quick else report_scenes()
    defaults = Settings()
    lines = ["# What the lighting options buy and cost", "",
             f"Machine: {machine_description(ctx)}. Resolution {size[0]}x{size[1]} with a {guard}-texel guard band, "
             "the accuracy report's scenes, cameras and G-buffers; inverse-square falloff, R = 6 % of each scene's "
             f"bounding-box diagonal; the pass's defaults otherwise (K = {defaults.directions} in {defaults.interleave}x"
             f"{defaults.interleave} interleaved sets). Truth: embree rays against the real triangles "
             f"({rays} stratified cosine-weighted rays per pixel, to 16 R). Times: whole pass (ms), the median of "
             f"{rounds} interleaved rounds after a warm-up, CPU clock around each dispatch on llvmpipe.", ""]
    thick_rows, bent_rows, cost_rows, pictures = [], [], [], []
    for name, scene, camera in scenes:
        frame = harness.frame(scene, camera)
        view = camera.view()
        rt_v, rt_bent = raytraced_lighting(frame.triangles, frame.world_p, frame.world_n, frame.radius, rays=rays)
        rt_v = rt_v.reshape(size[1], size[0])
        rt_bent_view = (rt_bent @ view[:3, :3].T).reshape(size[1], size[0], 3)
        shading_n = (frame.world_n @ view[:3, :3].T).reshape(size[1], size[0], 3)
        R = frame.radius
        grey = ctx.texture(frame.depth.size, 3, np.full((*frame.depth.size[::-1], 3), 0.6, np.float32).tobytes(),
                           dtype="f4")
        roughness = lambda f: dict(roughness=0.5)
        variants = {"default": ({}, None),
                    **{f"T={k:g}R": (dict(thickness=k * R), None) for k in THICKNESS_FACTORS},
                    "depth_tolerance 0.03": (dict(depth_tolerance=0.03), None),
                    "bent normals": (dict(bent_normals=True, resolution=1.0), None),
                    "specular occlusion": (dict(specular_occlusion=True, resolution=1.0), roughness),
                    "multi-bounce": (dict(multi_bounce=True), lambda f: dict(albedo=grey))}
        results = _timed_rounds(harness, frame, variants, rounds)
        m = frame.mask
        t0 = results["default"][1]

        def mae(v):
            return np.abs(v - rt_v)[m].mean(), (v - rt_v)[m].mean()

        base_mae, base_signed = mae(results["default"][0]["v"])
        cells = [name, f"{base_mae:.4f} ({base_signed:+.4f})"]
        for k in THICKNESS_FACTORS:
            out_k, t_k = results[f"T={k:g}R"]
            e, sgn = mae(out_k["v"])
            cells.append(f"{e:.4f} ({sgn:+.4f}) {100 * (e / base_mae - 1):+.0f} %, {t_k / t0:.2f}x")
        e, sgn = mae(results["depth_tolerance 0.03"][0]["v"])
        cells.append(f"{e:.4f} ({sgn:+.4f}) {100 * (e / base_mae - 1):+.0f} %")
        thick_rows.append(cells)

        bent = results["bent normals"][0]["bent"]
        bent = bent / np.linalg.norm(bent, axis=-1, keepdims=True)
        angle = np.degrees(np.arccos(np.clip(np.sum(bent * rt_bent_view, -1), -1, 1)))[m]
        normal_angle = np.degrees(np.arccos(np.clip(np.sum(shading_n * rt_bent_view, -1), -1, 1)))[m]
        occluded = m & (rt_v < 0.9)
        angle_occ = np.degrees(np.arccos(np.clip(np.sum(bent * rt_bent_view, -1), -1, 1)))[occluded]
        normal_occ = np.degrees(np.arccos(np.clip(np.sum(shading_n * rt_bent_view, -1), -1, 1)))[occluded]
        bent_rows.append([name, f"{angle.mean():.2f}", f"{np.percentile(angle, 90):.2f}", f"{normal_angle.mean():.2f}",
                          f"{occluded.sum()}", f"{angle_occ.mean():.2f}" if occluded.any() else "-",
                          f"{normal_occ.mean():.2f}" if occluded.any() else "-"])
        picture = images / f"lighting_{name}.png"
        _panels(picture, name, rt_v, results["default"][0]["v"], results[f"T={DEFAULT_FACTOR:g}R"][0]["v"], bent,
                rt_bent_view, m)
        pictures.append(picture)
        so_out, t_so = results["specular occlusion"]
        mb_out, t_mb = results["multi-bounce"]
        cost_rows.append([name, f"{t0:.1f}", f"{results[f'T={DEFAULT_FACTOR:g}R'][1] / t0:.2f}x",
                          f"{results['bent normals'][1] / t0:.2f}x", f"{t_mb / t0:.2f}x",
                          f"{mb_out['timings'].get('lighting', 0.0):.2f}", f"{t_so / t0:.2f}x",
                          f"{so_out['timings'].get('lighting', 0.0):.2f}"])
        grey.release()
        frame.depth.release()
        frame.normals.release()

    lines += ["## Thickness: error against the ray-traced truth", "",
              "Mean |V - V_rt| over non-sky pixels (signed mean in brackets: negative = too dark), the change from "
              "the default (infinitely thick depth buffer) and the time ratio. The last column is not the prior: the "
              "default pass with a tighter depth tolerance, for comparison.", ""]
    lines += markdown_table(["scene", "default"] + [f"thickness {k:g} R" for k in THICKNESS_FACTORS]
                            + ["depth_tolerance 0.03"], thick_rows) + [""]
    lines += ["## Bent normals: angle to the ray-traced mean unoccluded direction", "",
              "Degrees, mean and 90th percentile over non-sky pixels; beside it the angle of the shading normal itself "
              "(what using no bent normal costs), and the same two over the occluded pixels (ray-traced V < 0.9), "
              "where a bent normal matters.", ""]
    lines += markdown_table(["scene", "bent normal mean", "p90", "shading normal mean", "occluded pixels",
                             "bent normal (occluded)", "shading normal (occluded)"], bent_rows) + [""]
    lines += ["## Cost of each option", "",
              f"Time of the default pass and the ratio with each option (thickness at {DEFAULT_FACTOR:g} R; "
              "multi-bounce with a uniform albedo of 0.6; specular occlusion at roughness 0.5 includes the bent "
              "normals it needs); the lighting stage's own time beside each of its two uses.", ""]
    lines += markdown_table(["scene", "default ms", "thickness", "bent normals", "multi-bounce", "its stage ms",
                             "specular occlusion", "its stage ms"], cost_rows) + [""]
    lines += [f"![{p.stem}](images/{p.name})" for p in pictures] + [""]
    text = "\n".join(lines)
    out.write_text(text)
    print(text)
    return 0
