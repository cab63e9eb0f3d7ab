"""``lsao bench gpu``: every compared method's frame time at 1920x1080 and 3840x2160, measured
as a GPU measures it: one timer query around each whole pass (all stages), read back one frame
later so the CPU never waits on the frame it just submitted. Writes docs/gpu.md.

On a software renderer (llvmpipe) timer queries report nothing useful and compute runs inside
the dispatch call: there the CPU clock around each frame (with a finish) stands in, and the
report says so."""
from __future__ import annotations

import statistics
import time
from pathlib import Path

from tqdm import tqdm

from ..compute_pass import timer_kind
from ..context import create_context
from ..lsao_pass import LSAOPass
from ..render import Camera, courtyard
from ..settings import Settings
from .baselines import HBAOPass
from .harness import Harness
from .peers import XEGTAO_PRESETS, HBAOPlusPass, XeGTAOPass
from .tables import machine_description, markdown_table

SIZES = ((1920, 1080), (3840, 2160))
RUNS = ([(f"LSAO {p}", LSAOPass, dict(settings=Settings.preset(p))) for p in ("fast", "low", "medium", "high", "ultra")]
        + [(f"XeGTAO {q}", XeGTAOPass, dict(quality=q)) for q in XEGTAO_PRESETS]
        + [("HBAO+ defaults", HBAOPlusPass, {}), ("HBAO 2008 8x8", HBAOPass, dict(directions=8, steps=8))])


class FrameTimer:
    """Milliseconds per frame of ``fn``. ``gpu``: a timer query per frame, each read after the
    next frame is submitted (the last one at :meth:`close`); ``cpu``: finish, clock, finish."""

    def __init__(self, ctx, kind: str | None = None) -> None:
        self.ctx, self.kind = ctx, kind or timer_kind(ctx)
        self.times: list = []
        self._pending = None

    def frame(self, fn) -> None:
        if self.kind == "gpu":
            query = self.ctx.query(time=True)
            with query:
                fn()
            if self._pending is not None:
                self.times.append(self._pending.elapsed / 1e6)
            self._pending = query
            return
        self.ctx.finish()
        start = time.perf_counter()
        fn()
        self.ctx.finish()
        self.times.append((time.perf_counter() - start) * 1e3)

    def close(self) -> list:
        if self._pending is not None:
            self.times.append(self._pending.elapsed / 1e6)
            self._pending = None
        return self.times


def time_method(ctx, harness, frame, cls, settings, frames: int, warmup: int, kind=None) -> list:
    """Per-frame times of one method on one frame (after ``warmup`` untimed frames)."""
    with cls(ctx, harness.size, guard_band=harness.guard, radius=frame.radius, shaders=harness.shaders,
             **settings) as p:
        def one():
            p.run(frame.depth, frame.projection, frame.normals, linear_depth=True)
        for _ in range(warmup):
            one()
        timer = FrameTimer(ctx, kind)
        for _ in range(frames):
            timer.frame(one)
        return timer.close()


def run_gpu(out: Path | None = Path("docs/gpu.md"), sizes=SIZES, frames: int = 30, warmup: int = 5,
            kind: str | None = None) -> str:
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise ValueError(f"frames must be a positive integer, got {frames!r}")
    ctx = create_context()
    kind = kind or timer_kind(ctx)
    yard = courtyard()
    rows = []
    with tqdm(total=len(sizes) * len(RUNS), desc="lsao bench gpu", unit="run", disable=None) as progress:
        for size in sizes:
            cam = Camera.framing(yard.bounds, yaw=30, pitch=25)
            cam.zoom(0.65)
            harness = Harness(ctx, size, round(0.1 * min(size)), 1)
            frame = harness.frame(yard, cam)
            measured = {}
            for name, cls, settings in RUNS:
                progress.set_postfix_str(f"{size[0]}x{size[1]} {name}")
                measured[name] = time_method(ctx, harness, frame, cls, settings, frames, warmup, kind)
                progress.update()
            frame.release()
            harness.release()
            base = statistics.median(measured["LSAO medium"])   # the default
            for name, times in measured.items():
                med = statistics.median(times)
                rows.append([f"{size[0]}x{size[1]}", name, f"{med:.3f}", f"{min(times):.3f}", f"{med / base:.2f}"])
    how = ("timer queries around each whole pass, read one frame later" if kind == "gpu" else
           "CPU clock around each frame with glFinish (a software renderer: timer queries are meaningless here)")
    command = f"lsao bench gpu --sizes {','.join(f'{w}x{h}' for w, h in sizes)} --frames {frames}"
    lines = ["# GPU timings", "",
             f"Machine: {machine_description(ctx)}. Command: `{command}`.",
             f"Timer: {how}. {frames} frames after {warmup} untimed ones per method; the courtyard with the accuracy "
             "report's camera and radius, a guard band of 10 % of the smaller side, every method on the same "
             "G-buffer (linear depth and normals in; each method's every stage timed: linearize, prefilter, AO, "
             "denoise or blur, sweep and gather).", "",
             "Accuracy at these settings: docs/accuracy.md (the same methods, scored against a ray tracer).", "",
             *markdown_table(["resolution", "method", "median ms", "min ms", "/ LSAO medium (the default)"], rows), ""]
    if kind != "gpu":
        lines += ["These are CPU times of a software renderer, not GPU figures: on a GPU, `lsao bench gpu` (1920x1080 "
                  "and 3840x2160 by default) replaces this file.", ""]
    text = "\n".join(lines)
    if out is not None:
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    return text
