"""``lsao bench``: per-stage timings of the pass, printed as tables and written as markdown.

On llvmpipe every time is CPU time (perf_counter around dispatch + finish); on a GPU the
pass uses timer queries. Compare ratios within one run, not absolute times across machines.
"""
from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..testing import analytic
from ..context import create_context
from .. import segments
from ..lsao_pass import LSAOPass
from ..settings import WHOLE_LINES, Settings
from . import flow, gpu_model
from .memory_floor import MemoryFloorPass
from .tables import machine_description, markdown_table, publish

RESOLUTIONS = [(640, 360), (1280, 720), (1920, 1080)]
QUICK_RESOLUTIONS = [(160, 90), (320, 180)]
RADII = [0.05, 0.15, 0.5, 1.5, 5.0]
RADIUS = 0.5
PAPER = dict(estimator="paper", occluders="largest")   # the paper's algorithm: its estimator and stack
KNOBS = [("paper, largest (the paper)", PAPER), ("horizon, largest", dict(estimator="horizon", occluders="largest")),
         ("cosine, largest", dict(estimator="cosine", occluders="largest")),
         (f"horizon, stack {Settings().stack_capacity}", dict(estimator="horizon")),
         (f"cosine, stack {Settings().stack_capacity} (default)", {}),
         ("cosine, stack 16", dict(stack_capacity=16)), ("cosine, stack 32", dict(stack_capacity=32)),
         ("default, K = 8", dict(directions=8)), ("default, K = 32", dict(directions=32)),
         ("default, line spacing 2", dict(line_spacing=2.0)), ("default, sample spacing 2", dict(sample_spacing=2))]


class _Bench:
    def __init__(self, ctx, repeats: int) -> None:
        self.ctx, self.repeats = ctx, repeats
        self.frames: dict = {}

    def frame(self, size):
        if size not in self.frames:
            self.frames[size] = analytic.demo_scene().render(analytic.default_camera(size), size)
        return self.frames[size]

    def measure(self, size, depth=None, memory_floor=False, **settings) -> dict:
        """{stage: (median, min)} in ms over `repeats` runs after one warm-up; ``sweep_total``
        is the state stage plus the segments. Keeps the last run's dispatches, segment plan and
        checkpoint depths (:attr:`dispatches`, :attr:`plan`, :attr:`checkpoint_depths`)."""
        return self.interleaved(size, [settings], depth, memory_floor)[0]

    def interleaved(self, size, variants: list, depth=None, memory_floor=False) -> list:
        """:meth:`measure` for several settings at once, their runs alternating, so that a
        machine shared with other work slows them alike (their ratios are the figures).
        ``cpu`` is the process's CPU time per run (the software renderer's threads included:
        what other processes take from the machine does not count in it)."""
        frame = self.frame(size)
        data = frame.depth if depth is None else depth
        tex = self.ctx.texture(size, 1, np.ascontiguousarray(data).tobytes(), dtype="f4")
        cls = MemoryFloorPass if memory_floor else LSAOPass
        # these sections time the line sweep and its stages themselves: at full resolution
        passes = [cls(self.ctx, size, **{"resolution": 1.0, **settings}) for settings in variants]
        samples: list = [{} for _ in passes]
        try:
            for i in range(self.repeats + 1):
                for ao, into in zip(passes, samples):
                    ao.profile = True
                    self.ctx.finish()
                    cpu = time.process_time()
                    ao.run(tex, frame.projection, linear_depth=False)
                    self.ctx.finish()
                    cpu = (time.process_time() - cpu) * 1e3
                    if i:
                        t = dict(ao.timings, sweep_total=ao.timings["sweep"] + ao.timings.get("sweep_state", 0.0),
                                 cpu=cpu)
                        for k, v in t.items():
                            into.setdefault(k, []).append(v)
            first = passes[0]
            self.timer = first.timer
            self.dispatches, self.plan, self.checkpoint_depths = dict(first.dispatches), first.segments, \
                first.checkpoint_depths()
            self.settings = first.settings
        finally:
            for ao in passes:
                ao.release()
            tex.release()
        return [{k: (statistics.median(v), min(v)) for k, v in into.items()} for into in samples]


def _ms(t) -> str:
    return f"{t[0]:.1f} ({t[1]:.1f})"


DISPATCH_HEADER = ["resolution", "linearize", "normals", "sweep_state", "sweep", "gather", "segment length",
                   "samples / sweep invocation", "checkpoints (MiB)", "mean checkpoint depth"]


def _dispatch_row(size, bench) -> list:
    """The default mode's invocations per stage (``LSAOPass.dispatches``) and its segments."""
    n, plan, depths = bench.dispatches, bench.plan, bench.checkpoint_depths
    checkpoints = segments.checkpoint_bytes(plan.count, bench.settings.stack_capacity) if plan.segmented else 0
    return [f"{size[0]}x{size[1]}", *(f"{n.get(k, 0):,}" for k in DISPATCH_HEADER[1:6]), plan.length,
            f"{2 * int(plan.line_samples.sum()) / plan.count:.0f}", f"{checkpoints / 2 ** 20:.0f}",
            f"{depths.mean():.2f}" if depths is not None else "-"]


def run_benchmarks(out: Path | None = None, repeats: int = 5, quick: bool = False) -> int:
    load = os.getloadavg()[0]
    ctx = create_context()
    bench = _Bench(ctx, repeats)
    resolutions = QUICK_RESOLUTIONS if quick else RESOLUTIONS
    mid = resolutions[-2]
    steps = len(resolutions) + len(RADII) + 2 + len(KNOBS)
    progress = tqdm(total=steps, desc="lsao bench", unit="case", leave=False, disable=None)   # on a terminal only

    res_rows, floor_rows, per_px, dispatch_rows, ratio_rows, depths = [], [], [], [], [], []
    for size in resolutions:
        t = bench.measure(size, memory_floor=True, radius=RADIUS, **PAPER)
        for label, mode in (("default", {}), ("paper", PAPER)):
            gpu_length = flow.gpu_segment_length(Settings(**{"resolution": 1.0, **mode}), size, 0,   # a large GPU's
                                                 int(ctx.info["GL_MAX_SHADER_STORAGE_BLOCK_SIZE"]))
            segmented, whole = bench.interleaved(size, [dict(radius=RADIUS, segment_length=gpu_length, **mode),
                                                        dict(radius=RADIUS, segment_length=WHOLE_LINES, **mode)])
            if not mode:
                d = segmented                     # the default mode, for comparison
                dispatch_rows.append(_dispatch_row(size, bench))
                depths.append(bench.checkpoint_depths)
            ratio_rows.append([f"{size[0]}x{size[1]}", label, _ms(whole["sweep"]), _ms(segmented["sweep_state"]),
                               _ms(segmented["sweep"]), f"{segmented['sweep_total'][0] / whole['sweep'][0]:.2f}",
                               f"{segmented['total'][0] / whole['total'][0]:.2f}",
                               f"{segmented['cpu'][0] / whole['cpu'][0]:.2f}"])
        px = size[0] * size[1]
        per_px.append(t["total"][0] * 1e6 / px)
        res_rows.append([f"{size[0]}x{size[1]}", _ms(t["linearize"]), _ms(t["sweep_total"]), _ms(t["gather"]),
                         _ms(t["total"]), f"{per_px[-1]:.1f}", _ms(d["total"]), f"{d['total'][0] / t['total'][0]:.2f}"])
        floor_rows.append([f"{size[0]}x{size[1]}", _ms(t["sweep_total"]), _ms(t["memory_floor"]),
                           f"{t['sweep_total'][0] / t['memory_floor'][0]:.2f}"])
        progress.update()

    radius_rows, radius_sweeps, radius_totals, default_sweeps = [], [], [], []
    for r in RADII:
        t = bench.measure(mid, radius=r, **PAPER)
        d = bench.measure(mid, radius=r)           # the default mode (cosine, polyline stack)
        radius_sweeps.append(t["sweep_total"][0])   # medians, as every ratio here
        radius_totals.append(t["total"][0])
        default_sweeps.append(d["sweep_total"][0])
        radius_rows.append([r, _ms(t["sweep_total"]), _ms(t["gather"]), _ms(t["total"]), _ms(d["sweep_total"]), _ms(d["total"])])
        progress.update()

    frame = bench.frame(mid)
    half = frame.depth.copy()
    half[mid[1] // 2:] = 1.0      # top half (GL rows) is sky
    full_t = bench.measure(mid, radius=RADIUS, **PAPER)
    progress.update()
    half_t = bench.measure(mid, depth=half, radius=RADIUS, **PAPER)
    progress.update()
    knob_size = resolutions[0]
    knob_rows = []
    for label, settings in KNOBS:
        t = bench.measure(knob_size, radius=RADIUS, **settings)
        knob_rows.append([label, _ms(t["sweep_total"]), _ms(t["gather"]), _ms(t.get("normals", (0.0, 0.0))), _ms(t["total"])])
    progress.close()
    model_lines = bytes_sections(ctx, quick)

    spread = (max(radius_sweeps) - min(radius_sweeps)) / statistics.median(radius_sweeps)
    default_spread = (max(default_sweeps) - min(default_sweeps)) / statistics.median(default_sweeps)
    total_spread = (max(radius_totals) - min(radius_totals)) / statistics.median(radius_totals)
    lines = [
        "## The analytic demo: stages, radius, sky, knobs",
        "",
        f"Scene: the built-in analytic demo (floor, wall, box, sphere, pillar), the pass's defaults (K = 8 in 2x2 "
        f"sets) and radius {RADIUS} unless stated, depth only. The first four sections time the paper's estimator "
        f"and stack (estimator `paper`, occluders `largest`; the resolution and radius tables give the default "
        f"mode's times beside it); the fifth prices each knob; the last gives what the segments a large GPU gets "
        f"launch and cost here. A sweep time is its state stage plus its segments. "
        f"Median (min) of {repeats} runs after one warm-up, ms.",
        "",
        "### Stages by resolution",
        "",
        *markdown_table(["resolution", "linearize", "sweep", "gather", "total", "ns / pixel", "default mode: total",
                 "default / paper"], res_rows),
        "",
        f"Time per pixel varies by {100 * (max(per_px) - min(per_px)) / min(per_px):.0f} % across resolutions.",
        "",
        "### Sweep against its memory floor",
        "",
        "The floor kernel walks the same lines, reads the same depths and writes the same records without the "
        "stack logic.",
        "",
        *markdown_table(["resolution", "sweep", "memory floor", "sweep / floor"], floor_rows),
        "",
        f"### Radius sweep ({mid[0]}x{mid[1]}, {RADII[-1] / RADII[0]:.0f}x range)",
        "",
        *markdown_table(["radius", "sweep", "gather", "total", "default mode: sweep", "default mode: total"], radius_rows),
        "",
        f"Sweep cost spread over the radii (medians of runs): {100 * spread:.1f} % of the median. The pop rule's "
        "falloff weights make stacks a little deeper at large radii (more stack entries survive); the cost "
        f"per step stays bounded. Whole frame: {100 * total_spread:.1f} %. The default mode pops nothing, so "
        f"the radius only enters its arithmetic: its sweep spreads {100 * default_spread:.1f} %.",
        "",
        f"### Sky costs nothing ({mid[0]}x{mid[1]})",
        "",
        *markdown_table(["frame", "linearize", "sweep", "gather", "total"],
                [["no sky", _ms(full_t["linearize"]), _ms(full_t["sweep_total"]), _ms(full_t["gather"]), _ms(full_t["total"])],
                 ["half sky", _ms(half_t["linearize"]), _ms(half_t["sweep_total"]), _ms(half_t["gather"]), _ms(half_t["total"])]]),
        "",
        f"Half sky / no sky: {half_t['total'][0] / full_t['total'][0]:.2f} of the time.",
        "",
        f"### The price of each knob ({knob_size[0]}x{knob_size[1]}, depth only: normals reconstructed where used)",
        "",
        *markdown_table(["estimator, occluders / knob", "sweep", "gather", "normals", "total"], knob_rows),
        "",
        "Stack mode walks the line's polyline: one vertex evaluation per vertex per receiver and a two-point "
        "integral per piece that rises above the horizon. A plane is one vertex however long, a curved surface "
        f"one per ~35 degrees of turn, so capacity beyond what the scene holds costs little (stack {Settings().stack_capacity} / 16 / 32 "
        "above); against `largest` the walk and its pieces' integrals about double the sweep (docs/accuracy.md "
        "shows what they buy).",
        "",
        "### The segmented sweep: what each run launches",
        "",
        "Invocations per stage of one run in the default mode (`LSAOPass.dispatches`: workgroups x their size), its "
        "segments (`segment_length` 0: automatic) and the stack depth stored at the segment boundaries (this "
        "context's storage block limit, "
        f"{ctx.info['GL_MAX_SHADER_STORAGE_BLOCK_SIZE'] / 2 ** 20:.0f} MiB, bounds the checkpoints).",
        "",
        *markdown_table(DISPATCH_HEADER, dispatch_rows),
        "",
        "What segmenting costs here: the sweep with one invocation per line (`segment_length` = 8192) against "
        "the state stage plus the segments, their runs alternating (ratios of the medians; the last column "
        "compares the process's CPU time per frame, which other work on the machine does not inflate: the "
        "steadiest figure here). A CPU renderer is filled by a few "
        "thousand lines already, so it pays the state stage (the stack's upkeep a second time, and the "
        "checkpoints) and gains nothing; the results are identical (tests/test_segments.py).",
        "",
        *markdown_table(["resolution", "mode", "whole lines: sweep", "segmented: state", "segmented: sweep",
                         "sweep: segmented / whole", "frame: segmented / whole", "frame CPU time: segmented / whole"],
                        ratio_rows),
        "",
    ]
    lines = flow_sections(ctx, repeats, quick, out, load, bench.timer) + lines + model_lines
    text = "\n".join(lines)
    publish(text, out)
    return 0


def flow_sections(ctx, repeats: int, quick: bool, out, load: float, timer: str) -> list:
    """The report's head: the frame step by step against the peers, and the frontier."""
    measured = flow.measure(ctx, repeats, quick)
    size = (320, 180) if quick else flow.TIME_SIZE
    plot = None if out is None else Path(out).parent / "images" / "frontier.png"
    return [
        "# lsao_gl benchmark", "",
        f"Machine: {machine_description(ctx)}; load average {load:.1f} at the start (other work on the machine "
        "slows what runs beside it: compare within one table). Timer: "
        f"{'timer queries' if timer == 'gpu' else 'CPU clock around each stage with glFinish (a CPU renderer: these are CPU times, compare ratios)'}.",
        "",
        f"## The whole frame, step by step, against the peers ({size[0]}x{size[1]})", "",
        "Every method on the same G-buffer (linear depth and normals, guard band 10 % of the smaller side), "
        f"timed with every stage, the rounds interleaving all methods, the median of {repeats} (the round of the "
        "median frame gives the stages; a round now and then runs fast for every stage of a method alike, so the "
        "fastest of them would compare lucky rounds). `/ XeGTAO high` is the median over the rounds of each "
        "round's ratio, with its quartiles: on this shared 2-core machine one frame's time varies by about 10 % "
        "from round to round and the whole machine's speed drifts between runs, so two methods whose quartiles "
        "overlap 1 are level here, not ordered. The first rows are "
        "the data flow's changes that can still be switched off, each added to the one above: the automatic "
        "segments a large GPU gets (a state stage, checkpoints) against whole lines where the lines already fill "
        "the device (this CPU renderer), then the gather reading the pixel's own records at unit spacing instead "
        "of evaluating 8 candidate taps per orientation (both bit-identical). Gone, and not timed here: the "
        "surface-slope stage (a vec4 per input texel, now evaluated in the sweep), the stack's newest two "
        "entries read from the private array at every sample (now in registers) and the flat sample loop "
        "that ran a receiver's whole body masked for the occluder-only samples between two receivers (each "
        "receiver now sweeps those before it in an inner loop); together about 0.8x the sweep against the "
        "previous release's shaders in alternating runs, the same output to 2e-7. "
        "`dense_occluders=False` is a step not in the default (it loses 7 % on the Cornell box at 320x180, "
        "docs/accuracy.md). The error column is the mean |V - V_ray-traced| on the same scene and camera at "
        f"{flow.ERROR_SIZE[0]}x{flow.ERROR_SIZE[1]} ({flow.ERROR_RAYS} rays per pixel). `CPU time` is the "
        "process's CPU time per frame (what other work on the machine takes does not count in it).", "",
        *flow.frame_sections(measured, size),
        "## The per-pixel stages against XeGTAO's", "",
        "From the rounds above: each LSAO preset's gather + reconstruction (at its reduced size), its upsample "
        "and downsample (at the output's), each against XeGTAO High's stages of the same round (the median over "
        "the rounds of their ratio, with its quartiles): its denoise, the pass that reads a 3x3 neighbourhood per "
        "output pixel, and its prefilter, the pass that reads the depth buffer whole.", "",
        *flow.per_pixel_section(measured),
        "## The frontier: time against ray-traced error", "",
        "Every LSAO preset and the paper's algorithm (a reference, not a preset) beside XeGTAO's four and HBAO+ "
        "(from the tables above); a method is on the frontier when nothing faster has a lower error.", "",
        *flow.frontier_section(measured, plot),
    ]


def bytes_sections(ctx, quick: bool) -> list:
    """The report's counted work, bytes per frame, memory per resolution and the GPU model."""
    size = (320, 180) if quick else flow.BYTES_SIZE
    work_rows, measured, non_sky = flow.work_and_bytes(ctx, size)
    frames = []
    for label, (stages, counts) in measured.items():
        total = sum(r + w for r, w in stages.values())
        if counts is not None:
            ops = gpu_model.lsao_ops(counts, size[0] * size[1], stages)
        elif label.startswith("XeGTAO"):
            ops = gpu_model.xegtao_ops(non_sky, 3, 3)
        else:
            ops = gpu_model.hbao_plus_ops(non_sky)
        frames.append((label, total, ops))
    return [
        f"## What the sweep does, counted ({size[0]}x{size[1]} courtyard)", "",
        "The sweep's counters (`LSAOPass.count_work`), per non-sky output pixel: line samples through the stack's "
        "upkeep (with dense occluders, the texels between a set's receivers too), sky receivers skipped, "
        "receivers evaluated (one per orientation of the pixel's set and direction), polyline vertices walked "
        "by them and those that rose above the horizon (their pieces integrated).", "",
        *markdown_table(flow.WORK_HEADER, work_rows), "",
        f"## Bytes per {size[0]}x{size[1]} frame, counted the same way for every method", "",
        "Every load and store a stage's shader issues at its element's size, from the plan and the counters "
        "above (lsao_gl/bench/traffic.py lists the sizes): bytes requested, an upper bound on what a DRAM sees "
        "(a large GPU's L2 holds a 1080p depth buffer and serves the orientations' re-reads).", "",
        *markdown_table(flow.BYTES_HEADER, flow.byte_rows(measured)), "",
        "## Memory each pass holds, per resolution", "",
        "`allocated_bytes()` of each pass (buffers and textures it created, mips included); on a GPU LSAO also "
        "holds the checkpoints of its automatic segments (this CPU renderer sweeps whole lines and holds none).", "",
        *markdown_table(flow.MEMORY_HEADER, flow.memory_rows(ctx)), "",
        "## A model of the frame on two GPUs (no GPU measured)", "",
        "From the bytes above and operation counts per unit of counted work (lsao_gl/bench/gpu_model.py, "
        "estimates read off the shaders): the frame's memory time at the GPU's bandwidth against its arithmetic "
        f"time at its FP32 rate ({gpu_model.H100.name}: {gpu_model.H100.fp32_tflops} TFLOPS, "
        f"{gpu_model.H100.bandwidth_gbs:.0f} GB/s; {gpu_model.MID_RANGE.name}: {gpu_model.MID_RANGE.fp32_tflops} "
        f"TFLOPS, {gpu_model.MID_RANGE.bandwidth_gbs:.0f} GB/s). Both are lower bounds of a frame (latency, "
        "occupancy and divergence are not modelled); the larger says what binds first.", "",
        *markdown_table(gpu_model.HEADER, gpu_model.report_rows(frames)), "",
    ]
