"""``lsao bench spokes``: what the interleaved direction sets buy and what they cost.

For one set of K directions and for the sets at each preset: the spoke amplitude of a sphere on
a floor seen from above (:mod:`lsao_gl.testing.spokes`), the grazing streaks of the same seen
from a low pitch (:mod:`lsao_gl.testing.streaks`), the dark specks of the courtyard seen
from above (:mod:`lsao_gl.testing.specks`), the frame-to-frame change of a camera moving one
pixel per frame (:mod:`lsao_gl.bench.stability`), the mean error against the ray-traced and the
screen-space references on the accuracy report's scenes, and the time of every stage at
1280x720, the runs of all settings alternating so that load on a shared machine slows them
alike. It also draws the top-down courtyard crop, one set of K = 16 beside the default, for the
README."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..context import create_context
from ..functional import ambient_obscurance
from ..settings import PAPER_ALGORITHM, PRESETS, Settings, make_settings
from ..testing.specks import dark_specks, error_specks
from ..testing.spokes import sphere_on_floor, spoke_amplitude
from ..testing.streaks import PITCHES, sphere_on_floor_at_pitch, streak_residual
from .benchmark import RADIUS, _Bench
from .tables import machine_description, markdown_table, publish

BEFORE = dict(directions=16, interleave=1)     # the default before the sets
DEFAULT_LABEL = "default: K = 8 in 2x2 sets"
CONFIGS = [("K = 16, one set (the default before the sets)", BEFORE),
           ("K = 8, one set", dict(directions=8, interleave=1)),
           (DEFAULT_LABEL, {}),
           ("K = 16 in 2x2 sets", dict(directions=16)),
           ("K = 8 in 4x4 sets", dict(directions=8, interleave=4)),
           ("K = 28, one set", dict(directions=28, interleave=1)),
           ("K = 32, one set", dict(directions=32, interleave=1)),
           *((f"preset {name}", dict(settings=Settings.preset(name))) for name in PRESETS),
           ("the paper's algorithm (K = 16, one set, depth only; not a preset)",
            dict(settings=Settings(**PAPER_ALGORITHM)))]
STAGES = ("linearize", "normals", "sweep_state", "sweep", "gather", "reconstruct", "total")
TIMING_SIZE, QUICK_TIMING_SIZE = (1280, 720), (320, 180)
TOP_DOWN = dict(yaw=30, pitch=80, fov_y=50)
TOP_DOWN_SIZE = (960, 540)                     # the CLI's default size
IMAGE_NAME = "spokes_top_down.png"
CROP = (440, 230, 700, 420)                    # (left, top, right, bottom): the fountain, a ball, the steps
CROP_SCALE = 2                                 # each pixel drawn as 2x2, so single-pixel defects show


def _settings(config: dict) -> Settings:
    config = dict(config)
    return make_settings(config.pop("settings", None), **config)


def spoke_rows(ctx, size: int = 256) -> list:
    """[label, amplitude, a_K, a_2K, worst harmonic, ring obscurance] per configuration."""
    scene = sphere_on_floor(size=size, silhouette=size / 8)
    f = scene.frame
    rows = []
    for label, config in CONFIGS:
        s = _settings(config)
        v = ambient_obscurance(f.depth, f.projection, normals=f.normals, ctx=ctx, settings=s)
        sp = spoke_amplitude(v, scene, s.directions)
        rows.append([label, s.directions, s.interleave, f"{sp.amplitude:.4f}", f"{sp.harmonic_k:.4f}",
                     f"{sp.harmonic_2k:.4f}", f"{sp.worst_harmonic:.4f}", f"{sp.obscurance:.3f}"])
    return rows


def top_down_camera(yard):
    """The courtyard from above: yaw 30, pitch 80, 0.65 of the bounding-sphere framing distance
    (what ``lsao render --demo --pitch 80`` showed before cameras fitted the image)."""
    from ..render import Camera

    camera = Camera.framing(yard.object_bounds, depth_bounds=yard.bounds, **TOP_DOWN)
    camera.zoom(0.65)
    return camera


def speck_rows(ctx, size=TOP_DOWN_SIZE, rays: int = 128) -> tuple:
    """(the truth's own dark specks, [label, specks of V, too dark, too light] per
    configuration, {label: V (H, W), row 0 = top}) on the courtyard seen from above
    (:func:`top_down_camera`), judged against the ray-traced truth
    (:func:`lsao_gl.testing.specks.error_specks`)."""
    from ..lsao_pass import LSAOPass
    from ..render import courtyard
    from .harness import Harness
    from .references import RayHits

    yard = courtyard()
    guard = round(0.1 * min(size))
    harness = Harness(ctx, size, guard, 1)
    frame = harness.frame(yard, top_down_camera(yard))
    w, h = size
    rows, images = [], {}
    try:
        depth = np.frombuffer(frame.depth.read(), np.float32).reshape(h + 2 * guard, w + 2 * guard)
        depth = depth[guard:guard + h, guard:guard + w]
        truth = RayHits(frame.triangles, frame.world_p, frame.world_n, rays=rays, seed=0).visibility(
            frame.radius, "inverse_square").reshape(h, w)
        for label, config in CONFIGS:
            v = harness.visibility(LSAOPass, frame, settings=_settings(config), radius=yard.default_radius)
            too_dark, too_light = error_specks(v, truth, depth)
            rows.append([label, int(dark_specks(v, depth, margin=0.2).sum()), int(too_dark.sum()),
                         int(too_light.sum())])
            images[label] = v[::-1]
    finally:
        frame.release()
        harness.release()
    return int(dark_specks(truth, depth, margin=0.2).sum()), rows, images


def crop_at(size) -> tuple:
    """:data:`CROP` (chosen at TOP_DOWN_SIZE) for an image of ``size``."""
    scale = size[0] / TOP_DOWN_SIZE[0]
    return tuple(round(c * scale) for c in CROP)


def draw_panels(path: Path, panels: list, crop=CROP, scale: int = CROP_SCALE) -> None:
    """Side-by-side crops of (label, V (H, W) row 0 = top), enlarged ``scale`` times without
    smoothing, with their labels above."""
    from PIL import Image, ImageDraw

    left, top, right, bottom = crop
    w, h, label_h, gap = (right - left) * scale, (bottom - top) * scale, 20, 8
    sheet = Image.new("L", (len(panels) * w + (len(panels) - 1) * gap, h + label_h), 255)
    draw = ImageDraw.Draw(sheet)
    for i, (label, v) in enumerate(panels):
        crop_v = np.clip(np.nan_to_num(v[top:bottom, left:right], nan=1.0), 0.0, 1.0)
        tile = Image.fromarray(np.round(crop_v * 255).astype(np.uint8)).resize((w, h), Image.NEAREST)
        sheet.paste(tile, (i * (w + gap), label_h))
        draw.text((i * (w + gap) + 4, 4), label, fill=0)
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path)


def stability_rows(ctx) -> list:
    """[label, mean change, 99th percentile] of each configuration under a 1 px/frame camera."""
    from ..lsao_pass import LSAOPass
    from .stability import frame_to_frame_change, moving_frames

    frames, proj = moving_frames()
    rows = []
    for label, config in CONFIGS:
        r = frame_to_frame_change(ctx, LSAOPass, frames, proj, settings=_settings(config))
        rows.append([label, f"{r['mean']:.4f}", f"{r['p99']:.4f}"])
    return rows


def error_rows(ctx, quick: bool = False, falloff: str = "inverse_square") -> tuple:
    """(scene names, [label, MAE vs ray-traced / vs screen-space per scene]) of each
    configuration on the accuracy report's scenes at its size (one scene, few rays when quick)."""
    from ..lsao_pass import LSAOPass
    from .accuracy import QUICK_SIZE
    from .frontier import errors
    from .harness import Harness
    from .measurements import RT_RAYS
    from .references import RayHits
    from .report_scenes import report_scenes

    size = QUICK_SIZE if quick else (320, 180)
    harness = Harness(ctx, size, round(0.1 * min(size)), 1)
    scenes = report_scenes()[:1] if quick else report_scenes()
    table = {label: [] for label, _ in CONFIGS}
    try:
        for name, scene, camera in scenes:
            frame = harness.frame(scene, camera)
            try:
                hits = RayHits(frame.triangles, frame.world_p, frame.world_n, rays=32 if quick else RT_RAYS, seed=0)
                truths = (hits.visibility(frame.radius, falloff).reshape(size[1], size[0]),
                          harness.screen_space_reference(frame, falloff=falloff,
                                                         **(dict(azimuths=8, elevations=8, steps=48) if quick else {})))
                for label, config in CONFIGS:
                    v = harness.visibility(LSAOPass, frame, settings=_settings(config), falloff=falloff)
                    table[label].append("{:.4f} / {:.4f}".format(*(errors(v, t, frame.mask)["mae"] for t in truths)))
            finally:
                frame.release()
    finally:
        harness.release()
    return [name for name, _, _ in scenes], [[label, *cells] for label, cells in table.items()]


def stage_rows(ctx, repeats: int, size) -> list:
    bench = _Bench(ctx, repeats)
    times = bench.interleaved(size, [dict(settings=_settings(config), radius=RADIUS) for _, config in CONFIGS])
    base = times[0]["total"][0]      # medians (benchmark._Bench): a lucky round decides no figure
    return [[label, *(f"{t[k][0]:.1f}" if k in t else "-" for k in STAGES), f"{t['total'][0] / base:.2f}"]
            for (label, _), t in zip(CONFIGS, times)]


STREAK_GOAL = 0.0025


def streak_rows(ctx, size=(384, 216)) -> list:
    """[label, residual per pitch..., worst] per configuration (lsao_gl.testing.streaks)."""
    scenes = [sphere_on_floor_at_pitch(p, size=size) for p in PITCHES]
    rows = []
    for label, config in CONFIGS:
        s = _settings(config)
        residuals = []
        for scene in scenes:
            f = scene.frame
            v = ambient_obscurance(f.depth, f.projection, normals=f.normals, ctx=ctx, settings=s.replace(radius=scene.radius))
            residuals.append(streak_residual(v, scene).residual)
        rows.append([label, *(f"{r:.4f}" for r in residuals), f"{max(residuals):.4f}",
                     "yes" if max(residuals) <= STREAK_GOAL else "no"])
    return rows


def run_spokes(out: Path | None = None, image: Path | None = None, repeats: int = 3, quick: bool = False) -> int:
    """Print (and write to ``out``) the report; draw the README's crop into ``image``."""
    load = os.getloadavg()[0]
    ctx = create_context()
    spoke_size = 128 if quick else 256
    speck_size = (320, 180) if quick else TOP_DOWN_SIZE
    timing_size = QUICK_TIMING_SIZE if quick else TIMING_SIZE
    spokes = spoke_rows(ctx, spoke_size)
    streaks = streak_rows(ctx, (192, 108) if quick else (384, 216))
    truth_specks, specks, top_down = speck_rows(ctx, speck_size, rays=32 if quick else 128)
    stages = stage_rows(ctx, 1 if quick else repeats, timing_size)
    stability = stability_rows(ctx)
    scene_names, accuracy = error_rows(ctx, quick)
    if image is not None:
        draw_panels(image, [("before: one set of K = 16 directions", top_down[CONFIGS[0][0]]),
                            ("after: K = 8 in 2x2 interleaved sets, reconstructed (the default)",
                             top_down[DEFAULT_LABEL])], crop_at(speck_size))
    text = "\n".join([
        "# Direction sets: spokes, streaks, specks, stability, error and time", "",
        f"Machine: {machine_description(ctx)}; load average {load:.1f} at the start.", "",
        f"## Spoke amplitude ({spoke_size}x{spoke_size}, a sphere on a floor seen from straight above)", "",
        "The truth is constant on every circle about the contact point; a_K and a_2K are V's angular harmonics at "
        "K and 2K on circles from 1.1 to 2.6 silhouette radii (`lsao_gl.testing.spokes`), the amplitude their RMS "
        "norm; the worst harmonic is the largest of orders 1..4K (what else remains). The tests' limit is 0.005.", "",
        *markdown_table(["settings", "K", "sets n x n", "spoke amplitude", "a_K", "a_2K", "worst harmonic",
                         "ring obscurance"], spokes), "",
        "## Grazing streaks (a sphere on a floor seen at a low pitch)", "",
        "The fans of streaks a few sweep directions leave on a floor seen at a low angle "
        "(`lsao render --demo --mode ao --pitch 3`). The true obscurance is constant on every circle about the "
        "sphere's contact point; V is sampled along arcs of floor distance 1.3 to 4 sphere radii in front of the "
        "sphere (+-70 degrees), and the figure is the RMS of V about a degree-4 fit in the arc's angle "
        "(`lsao_gl.testing.streaks`; radius 4 sphere radii). Goal: at most "
        f"{STREAK_GOAL} at every pitch.", "",
        *markdown_table(["settings", *(f"pitch {p:g}" for p in PITCHES), "worst", "meets the goal"], streaks), "",
        f"## Specks (the courtyard from above, {speck_size[0]}x{speck_size[1]})", "",
        "Specks of V: pixels more than 0.2 darker than the second darkest adjacent pixel their depth continues "
        "to (`lsao_gl.testing.specks`). The ray-traced truth has such pixels itself, "
        f"{truth_specks} here: faces one pixel wide (risers, a rim's side) seen edge-on are darker than the "
        "surfaces around them. Judged against the truth instead (`error_specks`): too dark = isolated pixels "
        "more than 0.2 darker than the truth where their neighbours are not (dots that are not there); too "
        "light = the same the other way (a thin dark face erased).", "",
        *markdown_table(["settings", "specks of V", "too dark (vs ray-traced)", "too light (vs ray-traced)"], specks),
        "",
        "## Temporal stability (a camera moving one pixel per frame)", "",
        "`lsao bench stability`'s measure ([stability.md](stability.md)): the analytic demo scene at 96x72, an "
        "orthographic camera moving exactly one pixel per frame, mean and 99th percentile of |V(t+1)(x, y) - "
        "V(t)(x + 1, y)| over static surfaces. The sets are fixed to the screen, so a surface moving one pixel is "
        "seen by another set; one set of K directions at multiples of 45 degrees (K = 8) maps onto itself under "
        "a whole-pixel move, which flatters it here.", "",
        *markdown_table(["settings", "mean change", "99th percentile"], stability), "",
        f"## Mean error against the references ({'128x72, one scene, few rays' if quick else '320x180'}, "
        "inverse-square falloff)", "",
        "MAE against the ray-traced / the screen-space reference (`lsao bench accuracy`'s truths, the same "
        "G-buffer for all). These scenes are built of axis-aligned boxes, which one set of K = 16 (directions "
        "along the axes) sees along its own lines; any set turned off the axes, as three of every four pixels' "
        "are in 2x2 sets, loses that.", "",
        *markdown_table(["settings", *scene_names], accuracy), "",
        f"## Time per stage ({timing_size[0]}x{timing_size[1]}, ms, the median of {1 if quick else repeats} interleaved rounds)", "",
        "The benchmark's analytic demo frame, depth only (normals reconstructed from depth), runs of all rows "
        "alternating. On llvmpipe these are CPU times: compare the ratios (last column: total against one set of "
        "K = 16). `reconstruct` (the sets' merge) is the stage the sets added.", "",
        *markdown_table(["settings", *STAGES, "total / K = 16 one set"], stages), ""])
    publish(text, out)
    return 0
