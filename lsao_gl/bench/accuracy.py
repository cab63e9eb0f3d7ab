"""``lsao bench accuracy``: what accuracy costs in time. LSAO, the peers as their authors ship
them (XeGTAO, HBAO+) and the per-pixel baselines on identical G-buffers, timed with every stage
and scored against the ray-traced truth (real triangles: primary), the screen-space reference
(what a depth buffer knows: second) and, for XeGTAO, the quantity it was tuned for. Two steps:
:func:`measure` runs everything, :func:`format_report` writes the markdown and the figures."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from ..context import create_context
from ..settings import FALLOFFS
from . import accuracy_tables as tables
from .harness import REFERENCE_RAYS, Harness
from .measurements import RT_RAYS, measure_scene, steps_per_scene
from .methods import DESCRIPTIONS, METHODS
from .pairs import measure_pairs, pair_steps, pairs_table
from .report_extras import analytic_targets, scaling
from .report_scenes import left_out, report_scenes
from .tables import machine_description

QUICK_SIZE = (128, 72)
PAIR_SCENES = ("courtyard", "crease_stairs")


@dataclass
class AccuracyData:
    machine: str
    timer: str
    size: tuple
    guard: int
    repeats: int
    quick: bool
    scenes: list = field(default_factory=list)      # measurements.SceneData
    left_out: list = field(default_factory=list)    # (scene, reason)
    pairs: list = field(default_factory=list)       # pairs.measure_pairs rows
    analytic: list = field(default_factory=list)    # markdown lines
    scaling: list = field(default_factory=list)     # markdown lines
    load: list = field(default_factory=list)        # the machine's 1-minute load average, start and end


def _quick_methods():
    from dataclasses import replace
    keep = {"LSAO": (dict(preset="low"), dict(preset="high")), "XeGTAO": (dict(quality="low"), dict(quality="high")),
            "XeGTAO radius": (dict(quality="high", radius_scale=2.0),),
            "HBAO+": (dict(),), "HBAO 2008": (dict(directions=8, steps=8),), "slice march": (dict(slices=4, steps=8),)}
    return tuple(replace(m, grid=keep[m.family]) for m in METHODS if m.family in keep)


def measure(size=(320, 180), repeats: int = 3, quick: bool = False) -> AccuracyData:
    """Run every method on every report scene (one scene, small grids when ``quick``)."""
    ctx = create_context()
    size = QUICK_SIZE if quick else tuple(size)
    guard = round(0.1 * min(size))
    harness = Harness(ctx, size, guard, 1 if quick else repeats)
    methods = _quick_methods() if quick else METHODS
    entries = report_scenes()[:1] if quick else report_scenes()
    paired = [e for e in entries if e[0] in PAIR_SCENES][:1 if quick else None]
    data = AccuracyData(machine_description(ctx), harness_timer(ctx), size, guard, harness.repeats, quick,
                        left_out=[] if quick else left_out(), load=[os.getloadavg()[0]])
    total = len(entries) * steps_per_scene(methods) + pair_steps(len(paired), quick)
    with tqdm(total=total, desc="accuracy", unit="run", disable=None) as progress:
        for name, scene, camera in entries:
            data.scenes.append(measure_scene(harness, name, scene, camera, methods, quick=quick, progress=progress))
        progress.set_postfix_str("same-estimator pairs")
        data.pairs = measure_pairs(harness, paired, quick=quick, progress=progress)
    harness.release()
    data.analytic = analytic_targets(ctx)
    if not quick:
        data.scaling = scaling(ctx, repeats)
    data.load.append(os.getloadavg()[0])
    return data


def harness_timer(ctx) -> str:
    from ..compute_pass import timer_kind
    return ("CPU clock around each dispatch (llvmpipe runs compute synchronously)" if timer_kind(ctx) == "cpu"
            else "GPU timer queries per stage")


def _summary(scenes, falloff: str) -> list:
    """Sentences read off the headline table (every claim counted from it)."""
    lines = []
    for peer, settings in (("XeGTAO", tables.XEGTAO_DEFAULT), ("HBAO+", tables.HBAO_PLUS_DEFAULT)):
        better, ratios = [], []
        for s in scenes:
            ours, theirs = s.find("LSAO", falloff, tables.DEFAULT), s.find(peer, falloff, settings)
            if ours and theirs:
                e_o, e_t = ours.score("rt", falloff)["mae"], theirs.score("rt", falloff)["mae"]
                better.append((s.name, e_o < e_t, e_o / e_t))
                ratios.append(ours.ms / theirs.ms)
        if not better:
            continue
        wins = [n for n, b, _ in better if b]
        losses = [n for n, b, _ in better if not b]
        lines.append(f"- Against {peer} {'High' if peer == 'XeGTAO' else 'defaults'}: LSAO's default has the lower "
                     f"ray-traced error on {len(wins)} of {len(better)} scenes"
                     + (f" (not on {', '.join(losses)})" if losses else "")
                     + f"; its error is {min(r for *_, r in better):.2f}x to {max(r for *_, r in better):.2f}x the "
                     f"peer's, and it takes {min(ratios):.1f}x to {max(ratios):.1f}x the peer's time here.")
    return lines


def format_report(data: AccuracyData, out: Path) -> str:
    """The report's markdown (also written to ``out``) and its figures (beside it in images/)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .plots import error_plot, image_panel

    out = Path(out)
    images = out.parent / "images"
    images.mkdir(parents=True, exist_ok=True)
    scenes = data.scenes
    inv, quad = FALLOFFS
    lines = ["# What accuracy costs in time", "",
             f"Machine: {data.machine}. Times: {data.timer}, the median of {data.repeats} interleaved rounds after a "
             "warm-up (the machine is shared: a round now and then runs fast or slow for every stage alike, and the "
             "median is the figure neither decides), every stage of each method (linearize, "
             "prefilter, AO, denoise or blur, LSAO's sweep and gather), ms; each scene's passes are timed in "
             "interleaved rounds, so that load from other work slows every method alike. Load average "
             f"{data.load[0]:.1f} at the start, {data.load[-1]:.1f} at the end (2 cores: above 2, times are inflated; "
             "compare ratios within a table).",
             f"Resolution {data.size[0]}x{data.size[1]} with a {data.guard}-texel guard band; radius R = 6 % of each "
             "scene's bounding-box diagonal for every method; every method gets the same G-buffer (linear depth, "
             "normals). Both falloffs: inverse-square R^2 / (R^2 + d^2) and quadratic max(0, 1 - d^2 / R^2).",
             f"Truths: **ray-traced** (rt, primary): {64 if data.quick else RT_RAYS} stratified cosine-weighted rays "
             "per pixel against the real triangles (embree), unbounded reach; **screen-space** (ss, second): "
             f"{REFERENCE_RAYS['azimuths']} x {REFERENCE_RAYS['elevations']} cosine-weighted rays of "
             f"{REFERENCE_RAYS['steps']} steps marched through the depth buffer as a height field of infinite "
             "thickness, to 16 R (inverse-square) or R (quadratic): the limit of what a depth buffer knows; "
             "**own target**: XeGTAO's (cosine-weighted binary visibility within R, ray-traced).",
             "Errors over non-sky pixels: MAE = mean |V - V_ref|; signed = mean (V - V_ref), > 0 too light "
             "(bias); p99 = 99th percentile of |V - V_ref|. Seeds fixed.", ""]
    if data.quick:
        lines += ["**Quick run** (smoke test): one scene, small grids and few rays. Not for reading numbers.", ""]
    lines += ["Scenes: the built-in courtyard; the Stanford bunny and the original Cornell box (../shared/scenes, public "
              "domain); Keenan Crane's \"Spot\" (released into the public domain by its author; "
              "`spot_triangulated.obj` from his 3D model repository, also in alecjacobson/common-3d-test-models "
              "data/spot.zip) standing on a slab, read from `$LSAO_PUBLIC_SCENES` or `../public_scenes` (not part "
              "of this package); a crease-and-stairs test built in code."]
    for name, reason in data.left_out:
        lines += [f"Scene {name} left out: {reason}."]
    lines += ["", "Methods:", ""] + [f"- **{m.family}**: {DESCRIPTIONS[m.family]}." for m in METHODS] + [""]

    for f in FALLOFFS:
        lines += [f"## Headline ({f} falloff): LSAO's default against XeGTAO High and HBAO+, ray-traced error", "",
                  "MAE rt (signed), time.", "", *tables.headline(scenes, f), "", *_summary(scenes, f), ""]
    for f in FALLOFFS:
        lines += [f"## At equal ray-traced error ({f} falloff)", "",
                  "The time LSAO's frontier (its presets and one cheaper setting, interpolated log-log) needs for each "
                  "peer preset's ray-traced error, and the time each peer's presets need for each LSAO setting's. "
                  "\"converges to X\": the family's lowest error on this scene is X, above the target.", "",
                  *tables.equal_error(scenes, f), ""]
    lines += ["## Where LSAO loses", "",
              "Read off the tables of this report.", "", *tables.where_lsao_loses(scenes, data.pairs), ""]
    lines += ["## Converged error and bias", "",
              "Each family at its largest setting: what more samples cannot fix. A method of another estimator "
              "converges to its own quantity, not to the truth.", ""]
    for f in FALLOFFS:
        lines += [f"### {f}", "", *tables.converged(scenes, f, [m.family for m in METHODS]), ""]
    lines += ["## The references' noise floor", "",
              "Each truth computed twice with independent seeds: MAE between the two (one reference's own noise is "
              "about this / sqrt 2). Below it, differences between methods are noise. ss vs rt: what no screen-space "
              "method can see (hidden and thin geometry, off-screen occluders).", "", *tables.noise_floor(scenes), ""]
    lines += ["## XeGTAO against its own target", "",
              "XeGTAO's constants were tuned against a ray tracer computing cosine-weighted binary visibility within "
              "the radius; here each preset against that target (rt) and against the report's two truths. HBAO+ "
              "documents no target quantity (its 2x scale and power are artistic defaults), so it has none here.", "",
              *tables.own_target(scenes), ""]
    lines += ["## What the sweep itself buys: same-estimator pairs", "",
              "Inverse-square falloff, radius R, 4 R and 16 R of each scene's R; LSAO at the per-pixel methods' "
              "resolution (full resolution, K = 8, a stack of 16, dense occluders: "
              "lsao_gl.bench.pairs.FULL_RESOLUTION). "
              "LSAO horizon (with the horizon estimator) against HBAO 2008 (the same sin h - sin t estimator, per-step "
              "falloff); LSAO full resolution (cosine, stack) against the slice march (the same cosine measure, the "
              "falloff at each step). Per-pixel methods march "
              "4 x the radius on its grid of directions x steps; the time they need for LSAO's screen-space error is "
              "interpolated on their frontier. Errors: MAE against the screen-space reference at that radius (the "
              "quantity both estimate) and the ray-traced truth.", "", *pairs_table(data.pairs), ""]
    for s in scenes:
        plot, side = images / f"accuracy_{s.name}.png", images / f"accuracy_{s.name}_images.png"
        error_plot(plt, s, plot)
        image_panel(plt, s, side)
        lines += [f"## {s.name} ({s.triangle_count} triangles)", ""]
        for f in FALLOFFS:
            lines += [f"### {f}", "", *tables.scene_table(s, f), ""]
        lines += [f"![error vs time]({os.path.relpath(plot, out.parent)})", "",
                  f"![images]({os.path.relpath(side, out.parent)})", ""]
    lines += data.analytic + data.scaling
    lines += ["## How the peers are built", "",
              "Our GLSL, written from the authors' published sources (GameTechDev/XeGTAO XeGTAO.h/.hlsli; "
              "NVIDIAGameWorks/HBAOPlus GFSDK_SSAO.h and NVIDIA's public HBAO shaders). Differences from the shipped "
              "code: XeGTAO's working textures are float here but hold its 8-bit values (rounded as it stores them), "
              "its fast acos is the exact one, its fp32-depth nudge (0.99999) is used; its denoise is the 3x3 kernel "
              "of one pass (its default \"sharp\" level). HBAO+ renders 16 quarter-resolution layers; here one "
              "full-resolution pass computes the same values (each 4x4 phase with its own jitter, offsets in steps "
              "of 4 texels), so its cache behaviour on a GPU is not HBAO+'s. Both use the G-buffer's normals and "
              "do not support orthographic projections (neither does the shipped code, to our reading)."]
    text = "\n".join(lines) + "\n"
    out.write_text(text)
    return text


def run_accuracy(out: Path, size=(320, 180), repeats: int = 3, quick: bool = False, save: Path | None = None,
                 load: Path | None = None) -> int:
    """Measure (or ``load`` earlier measurements) and write the report; ``save`` keeps the
    measurements (a pickle) so that the report can be formatted again without measuring."""
    import pickle
    if load is not None:
        data = pickle.loads(Path(load).read_bytes())
    else:
        data = measure(size, repeats, quick)
    if save is not None:
        Path(save).write_bytes(pickle.dumps(data))
    text = format_report(data, out)
    print(text)
    print(f"wrote {out}")
    return 0
