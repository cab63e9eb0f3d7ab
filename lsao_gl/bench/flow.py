"""``lsao bench`` (first sections): the whole frame against the peers, step by step.

Each change of the data flow as a ratio of one run (the steps that can still be switched off:
the segments a GPU gets, the taps of the general gather), every preset beside XeGTAO's four
and HBAO+ on the courtyard and on a curved scene at 1280x720, the frontier of time against the
ray-traced error, the work the sweep does (its counters), the bytes every stage requests per
1080p frame, and the memory each pass holds per resolution.
"""
from __future__ import annotations

import statistics
import time

from .. import layout, segments
from ..lsao_pass import LSAOPass
from ..reduced import reduced_layout, reduced_settings
from ..render import Camera, courtyard
from ..settings import PAPER_ALGORITHM, PRESETS, WHOLE_LINES, Settings
from . import traffic
from .frontier import errors, frontier
from .harness import Harness
from .peers import XEGTAO_PRESETS, HBAOPlusPass, ReducedPeer, XeGTAOPass
from .references import RayHits
from .report_scenes import spheres_on_floor
from .tables import markdown_table

TIME_SIZE = (1280, 720)
ERROR_SIZE = (640, 360)
ERROR_RAYS = 256
BYTES_SIZE = (1920, 1080)
MEMORY_SIZES = ((640, 360), (1280, 720), (1920, 1080), (3840, 2160))
OLD = "old flow: GPU segments, gather taps"
# Reported beside the peers, not a target: XeGTAO as shipped at half resolution between LSAO's
# downsample and upsample, what a user could run the peer as too.
HALF_PEER = "XeGTAO high at 1/2 (LSAO's up/downsample)"


class TapGatherPass(LSAOPass):
    """The pass with the general gather (8 candidate taps per orientation) at every spacing:
    the flow before the unit-spacing gather read the pixel's own records."""

    def _gather_variant(self, source: int) -> dict:
        return dict(super()._gather_variant(source), UNIT_SPACING=0)


def gpu_segment_length(settings: Settings, size, guard: int, limit: int = 2 ** 31 - 1) -> int:
    """The segment length the automatic plan gives on a large GPU at this size, its checkpoints
    within ``limit`` bytes (the storage block limit of the context that will run it)."""
    if settings.resolution != 1.0:     # the reduced pass's lines
        size, guard = reduced_layout(size, guard, settings.reduction)
        settings = reduced_settings(settings, guard)
    input_size = (size[0] + 2 * guard, size[1] + 2 * guard)
    orients = layout.orientations(settings.directions, settings.line_spacing, settings.sample_spacing, input_size,
                                  guard, settings.interleave)
    plan = segments.plan(settings, orients, input_size, limit, segments.TARGET_INVOCATIONS)
    return plan.length if plan.segmented else WHOLE_LINES


# The default of the releases before the reduced resolution: full resolution, every texel swept.
PREVIOUS = Settings(resolution=1.0, dense_occluders=True)
# a reference beside the presets (not one: its spokes and streaks exceed their floors)
PAPER_LABEL = "the paper's algorithm (K = 16, one set, depth only)"


def methods(size, guard: int, limit: int) -> list:
    """(label, pass class, keyword arguments): the flow's steps, then the presets and the peers."""
    gpu_length = gpu_segment_length(PREVIOUS, size, guard, limit)
    steps = [(OLD, TapGatherPass, dict(settings=PREVIOUS.replace(segment_length=gpu_length))),
             ("+ whole lines on this device (automatic segments)", TapGatherPass, dict(settings=PREVIOUS)),
             ("+ the pixel's own records (the previous default)", LSAOPass, dict(settings=PREVIOUS)),
             ("+ receivers only (dense_occluders=False)", LSAOPass,
              dict(settings=PREVIOUS.replace(dense_occluders=False))),
             ("+ half resolution (the default: preset medium)", LSAOPass, dict(settings=Settings()))]
    presets = [(f"LSAO {name}", LSAOPass, dict(settings=Settings.preset(name))) for name in PRESETS]
    presets.append((PAPER_LABEL, LSAOPass, dict(settings=Settings(**PAPER_ALGORITHM))))
    peers = ([(f"XeGTAO {q}", XeGTAOPass, dict(quality=q)) for q in XEGTAO_PRESETS]
             + [("HBAO+ defaults", HBAOPlusPass, {}),
                (HALF_PEER, ReducedPeer, dict(quality="high", resolution=0.5))])
    return steps + presets + peers


def _block_limit(ctx) -> int:
    return int(ctx.info["GL_MAX_SHADER_STORAGE_BLOCK_SIZE"])


def scenes() -> list:
    yard = courtyard()
    cam = Camera.framing(yard.bounds, yaw=30, pitch=25)
    cam.zoom(0.65)
    return [("courtyard", yard, cam), spheres_on_floor()]


def _time(harness, frame, entries, repeats: int) -> list:
    """(whole-frame ms, that run's stage times, process CPU ms, every round's ms, every round's
    stage times) per entry, the first three the median of ``repeats`` rounds that interleave
    every method (the round of the median frame gives the stages). On this shared machine a
    round now and then runs up to 2x faster or slower for every stage alike (the linearize
    stage, the same work in every method, shows it): the fastest round is such a lucky one,
    the median is not."""
    passes = [harness.open(cls, frame, **kwargs) for _, cls, kwargs in entries]
    rounds: list = [[] for _ in passes]
    try:
        for _ in range(repeats):
            for i, p in enumerate(passes):
                cpu = time.process_time()
                ms = harness.once(p, frame)
                rounds[i].append((ms, dict(p.timings), (time.process_time() - cpu) * 1e3))
    finally:
        for p in passes:
            p.release()
    out = []
    for runs in rounds:
        ms = statistics.median_low(r[0] for r in runs)       # a round's own figure: its stages go with it
        stages = next(r[1] for r in runs if r[0] == ms)
        out.append((ms, stages, statistics.median(r[2] for r in runs), [r[0] for r in runs],
                    [r[1] for r in runs]))
    return out


def round_ratios(times: list, reference: list) -> tuple:
    """(median, lower quartile, upper quartile) over the rounds of one method's frame time
    divided by a reference method's in the same round: a slow stretch of the shared machine
    slows both of a round, so the ratio of each round is steadier than the ratio of two medians."""
    ratios = [t / r for t, r in zip(times, reference)]
    if len(ratios) < 2:
        return ratios[0], ratios[0], ratios[0]
    low, median, high = statistics.quantiles(ratios, n=4, method="inclusive")
    return median, low, high


def _errors(ctx, entries, scene, camera) -> list:
    harness = Harness(ctx, ERROR_SIZE, round(0.1 * min(ERROR_SIZE)), 1)
    frame = harness.frame(scene, camera)
    try:
        w, h = ERROR_SIZE
        truth = RayHits(frame.triangles, frame.world_p, frame.world_n, rays=ERROR_RAYS, seed=0).visibility(
            frame.radius).reshape(h, w)
        out = []
        for _, cls, kwargs in entries:
            p = harness.open(cls, frame, **kwargs)
            out.append(errors(p.read(), truth, frame.mask)["mae"])
            p.release()
        return out
    finally:
        frame.release()
        harness.release()


def measure(ctx, repeats: int, quick: bool = False) -> list:
    """Per scene: (name, entries, [(ms, stages, cpu ms)], [MAE])."""
    size = (320, 180) if quick else TIME_SIZE
    guard = round(0.1 * min(size))
    out = []
    for name, scene, camera in (scenes()[:1] if quick else scenes()):
        entries = methods(size, guard, _block_limit(ctx))
        harness = Harness(ctx, size, guard, repeats)
        frame = harness.frame(scene, camera)
        try:
            times = _time(harness, frame, entries, repeats)
        finally:
            frame.release()
            harness.release()
        out.append((name, entries, times, _errors(ctx, entries, scene, camera)))
    return out


def frame_sections(measured, size) -> list:
    lines = []
    for name, entries, times, maes in measured:
        labels = [e[0] for e in entries]
        old = times[labels.index(OLD)][0]
        xe_cpu, xe_rounds = times[labels.index("XeGTAO high")][2:4]
        rows = []
        for label, (ms, stages, cpu, rounds, _), mae in zip(labels, times, maes):
            parts = ", ".join(f"{k} {v:.0f}" for k, v in stages.items() if k != "total")
            ratio, low, high = round_ratios(rounds, xe_rounds)
            rows.append([label, f"{ms:.0f}", f"{ms / old:.2f}", f"{ratio:.2f}", f"{low:.2f} to {high:.2f}",
                         f"{cpu / xe_cpu:.2f}", f"{mae:.4f}", parts])
        lines += [f"### {name}, {size[0]}x{size[1]}", "",
                  *markdown_table(["method", "ms", "/ old flow", "/ XeGTAO high (per round)", "its quartiles",
                                   "CPU time / XeGTAO high", f"MAE vs ray-traced ({ERROR_SIZE[0]}x{ERROR_SIZE[1]})",
                                   "stages (ms)"], rows), ""]
    return lines


# The per-pixel stages of LSAO's presets against XeGTAO High's (issue 25's goal 1 compares the
# first pair): LSAO's stages at the reduced size, then the full-size ones, and XeGTAO's.
PER_PIXEL = ((("gather", "reconstruct"), ("denoise",)), (("upsample",), ("denoise",)),
             (("downsample",), ("prefilter",)))


def per_pixel_rows(measured) -> list:
    """Rows (scene, preset, then per PER_PIXEL pair its ms and the median over the rounds of
    its ratio to XeGTAO High's stages of the same round, with the quartiles)."""
    rows = []
    for name, entries, times, _ in measured:
        labels = [e[0] for e in entries]
        xe = times[labels.index("XeGTAO high")][4]
        for label, t in zip(labels, times):
            if not label.startswith("LSAO"):
                continue
            row = [name, label]
            for ours, theirs in PER_PIXEL:
                mine = [sum(r.get(k, 0.0) for k in ours) for r in t[4]]
                ref = [sum(r[k] for k in theirs) for r in xe]
                ratio, low, high = round_ratios(mine, ref)
                row += [f"{statistics.median(mine):.1f}", f"{ratio:.2f} ({low:.2f} to {high:.2f})"]
            rows.append(row)
    return rows


def per_pixel_section(measured) -> list:
    header = ["scene", "method"]
    for ours, theirs in PER_PIXEL:
        header += [" + ".join(ours) + " (ms)", f"/ XeGTAO high's {' + '.join(theirs)} (per round, quartiles)"]
    return markdown_table(header, per_pixel_rows(measured)) + [""]


def frontier_section(measured, plot_path=None) -> list:
    """The frontier per scene: every LSAO preset, XeGTAO's four and HBAO+ (the flow's steps left
    out: the default appears as LSAO medium)."""
    lines = []
    figures = []
    for name, entries, times, maes in measured:
        kept = [(label, t, mae) for (label, _, _), t, mae in zip(entries, times, maes)
                if not label.startswith(("old", "+"))]
        points = [(label, t[0], mae) for label, t, mae in kept]
        rounds = {label: t[3] for label, t, _ in kept}
        best = set(frontier([(t, e) for _, t, e in points]))
        rows = [[label, f"{t:.0f}", f"{e:.4f}", "yes" if (t, e) in best else "",
                 dominated_by(label, e, points, rounds)]
                for label, t, e in sorted(points, key=lambda x: x[1])]
        lines += [f"### {name}", "", *markdown_table(["method", "ms", "MAE vs ray-traced", "on the frontier",
                                                       "LSAO presets as fast with a lower error (time / its, per round)"],
                                                      rows), ""]
        figures.append((name, points, best))
    if plot_path is not None:
        _plot(figures, plot_path)
        lines += [f"![frontier]({plot_path.parent.name}/{plot_path.name})", ""]
    return lines


def dominated_by(label: str, mae: float, points, rounds: dict) -> str:
    """For a peer's row: the LSAO presets with a lower error whose frame took at most the peer's
    (the median over the rounds of the two frames' ratio in the same round), each with that
    ratio ("none" when no preset does); empty for LSAO's own rows. ``rounds``: label -> the
    frame time of every round."""
    if label.startswith("LSAO"):
        return ""
    beat = []
    for other, _, e in points:
        if other.startswith("LSAO") and e < mae:
            ratio = round_ratios(rounds[other], rounds[label])[0]
            if ratio <= 1.0:
                beat.append(f"{other.split(' ', 1)[1]} ({ratio:.2f})")
    return ", ".join(beat) or "none"


def _plot(figures, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(figures), figsize=(5.5 * len(figures), 4.2), squeeze=False)
    for ax, (name, points, best) in zip(axes[0], figures):
        for family, colour in (("LSAO", "C0"), ("XeGTAO", "C1"), ("HBAO+", "C2"), ("the paper's", "C3")):
            pts = [(t, e, label) for label, t, e in points if label.startswith(family)]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", color=colour, label=family)
            for t, e, label in pts:
                ax.annotate(label.split(" ", 1)[1], (t, e), fontsize=6, xytext=(3, 3), textcoords="offset points")
        line = sorted(best)
        ax.plot([p[0] for p in line], [p[1] for p in line], "-", color="0.5", lw=0.8, label="frontier")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("whole frame (ms, every stage)")
        ax.set_ylabel("MAE vs ray-traced")
        ax.set_title(name, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def work_and_bytes(ctx, size=BYTES_SIZE) -> tuple:
    """The sweep's counters and every method's requested bytes per frame on the courtyard at
    ``size``: (work rows, {method: (bytes per stage, LSAO work counts or None)}, non-sky pixels)."""
    name, scene, camera = scenes()[0]
    guard = round(0.1 * min(size))
    harness = Harness(ctx, size, guard, 1)
    frame = harness.frame(scene, camera)
    non_sky = int(frame.mask.sum())
    measured, work_rows = {}, []
    try:
        gpu_length = gpu_segment_length(Settings(), size, guard, _block_limit(ctx))
        for label, settings in (("LSAO default, this device", Settings()),
                                ("LSAO default, GPU segments", Settings(segment_length=gpu_length)),
                                *((f"LSAO {name}", Settings.preset(name)) for name in PRESETS if name != "medium"),
                                ("LSAO previous default (full resolution)", PREVIOUS)):
            p = harness.open(LSAOPass, frame, settings=settings)
            p.count_work = True
            harness.once(p, frame)
            counts = p.work_counts()
            depths = p.checkpoint_depths()
            depth = float(depths.mean()) if depths is not None and len(depths) else 0.0
            measured[label] = (traffic.lsao_bytes(p, counts, non_sky, depth), counts)
            p.release()
            for stage, c in counts.items():
                work_rows.append([label, stage, *(f"{v / non_sky:.2f}" for v in c.values()),
                                  f"{c['vertices_walked'] / max(1, c['receivers']):.2f}"])
        measured["XeGTAO high"] = (traffic.xegtao_bytes(size, guard, "high", non_sky), None)
        measured["HBAO+ defaults"] = (traffic.hbao_plus_bytes(size, guard, non_sky), None)
    finally:
        frame.release()
        harness.release()
    return work_rows, measured, non_sky


def byte_rows(measured: dict) -> list:
    xe = sum(r + w for r, w in measured["XeGTAO high"][0].values())
    rows = []
    for label, (stages, _) in measured.items():
        total = sum(r + w for r, w in stages.values())
        per = ", ".join(f"{k} {(r + w) / 1e6:.0f}" for k, (r, w) in stages.items())
        rows.append([label, f"{sum(r for r, _ in stages.values()) / 1e6:.0f}",
                     f"{sum(w for _, w in stages.values()) / 1e6:.0f}", f"{total / 1e6:.0f}", f"{total / xe:.2f}", per])
    return rows


def memory_rows(ctx) -> list:
    rows = []
    for size in MEMORY_SIZES:
        guard = round(0.1 * min(size))
        held = {}
        for label, cls, kwargs in (("LSAO default", LSAOPass, {}), ("LSAO low", LSAOPass, dict(settings=Settings.preset("low"))),
                                   ("XeGTAO high", XeGTAOPass, {}), ("HBAO+", HBAOPlusPass, {})):
            p = cls(ctx, size, guard_band=guard, radius=1.0, **kwargs)
            held[label] = sum(p.allocated_bytes().values())
            if cls is LSAOPass:
                held[label + ", GPU"] = held[label] + traffic.gpu_checkpoint_bytes(p)
            p.release()
        xe = held["XeGTAO high"]
        rows.append([f"{size[0]}x{size[1]}", *(f"{held[k] / 2 ** 20:.0f} ({held[k] / xe:.1f}x)" for k in
                     ("LSAO default", "LSAO default, GPU", "LSAO low", "LSAO low, GPU")),
                     f"{xe / 2 ** 20:.0f}", f"{held['HBAO+'] / 2 ** 20:.0f}"])
    return rows


MEMORY_HEADER = ["resolution (guard 10 %)", "LSAO default, this device (MiB, / XeGTAO)", "LSAO default, GPU segments",
                 "LSAO low, this device", "LSAO low, GPU segments", "XeGTAO high", "HBAO+"]
WORK_HEADER = ["pass", "stage", "samples", "sky steps", "receivers", "vertices walked", "vertices rising",
               "walked / receiver"]
BYTES_HEADER = ["method", "read (MB)", "written (MB)", "total (MB)", "/ XeGTAO high", "per stage (MB)"]
