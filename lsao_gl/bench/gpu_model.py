"""A paper model of one frame on two GPUs, from what the passes were counted to do: the bytes
each stage requests (lsao_gl.bench.traffic) and, for the sweep, its work counters. It says
which bound a frame meets first; it measures nothing.

Operation counts per unit of work are read off the shaders (FP32 instructions; a square root,
divide, acos or exp as one) and are estimates: the model gives the arithmetic and the memory
bound side by side, and which is larger, rather than a time to trust.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GPU:
    name: str
    fp32_tflops: float
    bandwidth_gbs: float


H100 = GPU("NVIDIA H100 SXM", 67.0, 3350.0)
MID_RANGE = GPU("a mid-range GPU (RTX 4060 class)", 15.1, 272.0)

# The sweep (glsl/core/sweep.comp), per counted unit of work.
UPKEEP_OPS = 60        # a line sample: its texel, slope, view position, the straightness test
SKY_STEP_OPS = 8       # a sky receiver skipped: its texel and depth test
RECEIVER_OPS = 120     # a receiver: tangent plane, slice frame and normal, the open measure (acos), record
VERTEX_OPS = 20        # a polyline vertex walked: direction and distance to it
RISING_OPS = 45        # a vertex above the horizon: the piece's two-point integral (two falloffs)
# The per-pixel stages, per output pixel.
# The reconstruction: 8 neighbour weights, and the decode (view position, normal) of the window's
# texels, 4 per pixel in its 2 x 2 blocks.
PIXEL_OPS = {"linearize": 6, "gather": 12, "reconstruct": 8 * 15 + 4 * 20, "normals": 40}
# XeGTAO (glsl/bench/xegtao_main.comp) and HBAO+ (hbao_plus.comp): per sample and per slice/direction.
XEGTAO_SAMPLE_OPS, XEGTAO_SLICE_OPS, XEGTAO_PIXEL_OPS = 25, 80, 150
HBAO_SAMPLE_OPS, HBAO_PIXEL_OPS = 22, 60


def lsao_ops(counts: dict, pixels: int, stages) -> float:
    """Operations of one LSAO frame from its work counters (per stage) and its stages' names."""
    ops = 0.0
    for c in counts.values():
        ops += (c["samples"] * UPKEEP_OPS + c["sky_steps"] * SKY_STEP_OPS + c["receivers"] * RECEIVER_OPS
                + c["vertices_walked"] * VERTEX_OPS + c["vertices_rising"] * RISING_OPS)
    return ops + pixels * sum(PIXEL_OPS.get(s, 0) for s in stages)


def xegtao_ops(pixels: int, slices: int, steps: int) -> float:
    return pixels * (XEGTAO_PIXEL_OPS + slices * (XEGTAO_SLICE_OPS + 2 * steps * XEGTAO_SAMPLE_OPS) + 2 * 14)


def hbao_plus_ops(pixels: int, directions: int = 8, steps: int = 4) -> float:
    return pixels * (HBAO_PIXEL_OPS + directions * steps * HBAO_SAMPLE_OPS + 2 * 9 * 8)


def bounds(total_bytes: float, ops: float, gpu: GPU) -> tuple:
    """(memory ms, arithmetic ms) of a frame on ``gpu``."""
    return total_bytes / (gpu.bandwidth_gbs * 1e6), ops / (gpu.fp32_tflops * 1e9)


def report_rows(frames: list) -> list:
    """Rows for (label, total bytes, ops) frames on both GPUs: each bound and which binds."""
    rows = []
    for label, total, ops in frames:
        row = [label, f"{total / 1e6:.0f}", f"{ops / 1e9:.2f}"]
        for gpu in (H100, MID_RANGE):
            memory, arithmetic = bounds(total, ops, gpu)
            row += [f"{memory:.3f}", f"{arithmetic:.3f}", "memory" if memory > arithmetic else "arithmetic"]
        rows.append(row)
    return rows


HEADER = ["frame", "bytes (MB)", "G operations",
          f"{H100.name}: memory ms", "arithmetic ms", "bound",
          f"{MID_RANGE.name}: memory ms", "arithmetic ms", "bound"]
