"""Bytes per frame, counted the same way for every method: each load and store a stage's shader
issues, at its element's size, summed over the frame (bytes requested, before any cache), from
the pass's own plan and, for LSAO's sweep, from its work counters (LSAOPass.count_work).

What a DRAM sees is less (a depth buffer re-read by every orientation stays in a large GPU's
L2); these are the figures to compare between methods, and an upper bound on DRAM traffic.
The per-access sizes follow the shaders (glsl/core, glsl/bench) and are listed below; the
harness feeds every method R32F linear depth and RGB32F normals.
"""
from __future__ import annotations

import math

from .. import segments
from ..compute_pass import blocks_over
from ..constants import MERGE_KERNELS, RECONSTRUCT_BLOCKS, UPSAMPLE_BLOCKS
from ..lsao_pass import LSAOPass, record_bytes
from .peers import XEGTAO_MIPS, XEGTAO_PRESETS

DEPTH = 4            # a view z (R32F / float buffer)
NORMAL = 12          # an app normal (RGB32F)
ORIENTATION = 64     # the std430 Orientation struct (lines.glsl)
UNMERGED = 16        # the gather's (z, V, octahedral n) per pixel for the reconstruction (rgba32f)
SLOPE_TAPS = 1       # depths a line sample reads beside its texel on a plane (slope_toward; up to 4 at edges)
HBAO_DIRECTIONS = 8  # glsl/bench/hbao_plus.comp


def _rw(read: float, written: float) -> tuple:
    return (int(read), int(written))


REDUCED_NORMAL = 16  # a reduced texel's normal (rgba32f)
PLANE = 8            # a reduced texel's tangent plane for the upsample (rg32ui, glsl/core/planes.glsl)
UPSAMPLE_TAP_SIDE = 4   # glsl/core/upsample.comp: 4 x 4 taps (plane and V) per cell of the reduced grid


def reduced_bytes(p: LSAOPass, counts: dict, non_sky: int, checkpoint_depth: float = 0.0) -> dict:
    """{stage: (read, written)} of a pass at a reduced resolution: its normals from depth (if
    any) at the input size, no linearize (the full-resolution stages read the app's depth where
    they need it), the downsample (every input texel, and the chosen texel's normal, per
    reduced texel), the reduced pass's own stages (:func:`lsao_bytes` of ``p.reduced.inner``,
    its non-sky pixels estimated as ``non_sky`` / n^2) and the upsample (per block of cells of the
    reduced grid, UPSAMPLE_BLOCKS, the taps of plane and V of its cells' 4 x 4 windows; per
    output pixel its depth and, where not sky, its normal)."""
    inner = p.reduced.inner
    n = p.reduced.n
    n_in = p.input_size[0] * p.input_size[1]
    n_low = inner.input_size[0] * inner.input_size[1]
    n_out = p.size[0] * p.size[1]
    normal = NORMAL if p.settings.estimator != "paper" else 0
    out = {}        # no linearize: the stages below read the app's depth (DEPTH per texel read)
    if "normals" in p.dispatches:
        out["normals"] = _rw(5 * DEPTH * n_in, 16 * n_in)
    out["downsample"] = _rw(DEPTH * n_in + normal * n_low,
                            n_low * (DEPTH + PLANE + (REDUCED_NORMAL if normal else 0)))
    for stage, rw in lsao_bytes(inner, counts, non_sky // (n * n), checkpoint_depth).items():
        if stage != "linearize":     # the downsample wrote its view z
            out[stage] = rw
    block = UPSAMPLE_BLOCKS[n]
    blocks = math.prod(blocks_over(p.reduced.upsample_cells()[1], block))
    taps = math.prod(UPSAMPLE_TAP_SIDE + b - 1 for b in block)
    out["upsample"] = _rw(blocks * taps * (PLANE + DEPTH) + DEPTH * n_out + non_sky * normal, DEPTH * n_out)
    return out


def lsao_bytes(p: LSAOPass, counts: dict, non_sky: int, checkpoint_depth: float = 0.0) -> dict:
    """{stage: (read, written)} of one run of ``p`` (its settings and plan as they ran) from
    ``counts`` (:meth:`LSAOPass.work_counts` of that run), ``non_sky`` output pixels and the
    mean stack depth stored at a segment boundary (segmented plans only)."""
    if p.reduced is not None:
        return reduced_bytes(p, counts, non_sky, checkpoint_depth)
    s = p.settings
    n_in = p.input_size[0] * p.input_size[1]
    n_out = p.size[0] * p.size[1]
    record = record_bytes(s)
    normal = NORMAL if s.estimator != "paper" else 0
    out = {"linearize": _rw(DEPTH * n_in, DEPTH * n_in)}
    if "normals" in p.dispatches:
        out["normals"] = _rw(5 * DEPTH * n_in, 16 * n_in)
    sample = DEPTH * (1 + SLOPE_TAPS)
    checkpoints = 0
    if p.segments.segmented:
        stored = int(p.segments.stored_checkpoints().sum())
        checkpoints = stored * 16 * (1 + checkpoint_depth)
        state = counts["sweep_state"]
        out["sweep_state"] = _rw(state["samples"] * sample + state["sky_steps"] * DEPTH
                                 + 2 * p.total_lines * (ORIENTATION + 8), checkpoints)
    sweep = counts["sweep"]
    # a receiver: its normal; the forward walk writes its record, the backward one reads and adds
    out["sweep"] = _rw(sweep["samples"] * sample + sweep["sky_steps"] * DEPTH + sweep["receivers"] * (normal + record / 2)
                       + p.segments.count * (ORIENTATION + 8) + checkpoints,
                       sweep["receivers"] * record)
    unit = s.line_spacing == 1 and s.sample_spacing == 1
    taps = 1 if unit else 4
    merged = p.reconstructs
    # merged: the gather also reads the pixel's normal and writes (z, V, n) for the reconstruction;
    # merging in blocks it reads the normal and writes V (the block's pixels are its own)
    out["gather"] = _rw(DEPTH * n_out + non_sky * (s.orientation_count * taps * (record + (0 if unit else DEPTH))
                                                   + (normal if merged or p.merges_in_blocks else 0)),
                        (UNMERGED if merged else DEPTH) * n_out)
    if merged:     # per block of RECONSTRUCT_BLOCKS pixels, the merge window of (z, V, n) they share
        block = RECONSTRUCT_BLOCKS[s.interleave]
        reach = len(MERGE_KERNELS[s.interleave]) // 2
        blocks = math.prod(blocks_over(p.size, block))
        window = math.prod(b + 2 * reach for b in block)
        out["reconstruct"] = _rw(blocks * window * UNMERGED, DEPTH * n_out)
    return out


def xegtao_bytes(size, guard: int, quality: str, non_sky: int) -> dict:
    """XeGTAO's stages (glsl/bench/xegtao_*.comp), as shipped: the prefilter reads the app's depth
    (no linearize stage) and writes its mip chain; the main pass gathers 8 depths (the texel and
    its 4 neighbours for the edges, two gathers), reads the normal and 2 x steps depth samples per
    slice, and writes its term and edges; the denoise gathers 12 edges and 16 terms per 2 pixels."""
    w, h = size
    n_in, n_out = (w + 2 * guard) * (h + 2 * guard), w * h
    slices, steps = XEGTAO_PRESETS[quality]
    mips = sum(4 ** -level for level in range(XEGTAO_MIPS))
    return {"prefilter": _rw(DEPTH * n_in, DEPTH * mips * n_in),
            "main": _rw(8 * DEPTH * n_out + non_sky * (NORMAL + slices * 2 * steps * DEPTH), 8 * n_out),
            "denoise": _rw(n_out * (12 + 16) // 2 * 4, DEPTH * n_out)}


def hbao_plus_bytes(size, guard: int, non_sky: int, steps: int = 4, blur_radius: int = 4) -> dict:
    """HBAO+ (glsl/bench/hbao_plus*.comp): the AO pass reads the normal, its depth and
    directions x steps depth samples and writes (AO, depth); each blur pass reads 2 r + 1 of
    them and writes one."""
    w, h = size
    n_in, n_out = (w + 2 * guard) * (h + 2 * guard), w * h
    taps = 2 * blur_radius + 1
    return {"linearize": _rw(DEPTH * n_in, DEPTH * n_in),
            "ao": _rw(DEPTH * n_out + non_sky * (NORMAL + HBAO_DIRECTIONS * steps * DEPTH), 8 * n_out),
            "blur_x": _rw(8 * taps * n_out, 8 * n_out),
            "blur_y": _rw(8 * taps * n_out, DEPTH * n_out)}


def gpu_checkpoint_bytes(p: LSAOPass) -> int:
    """The checkpoints ``p`` would hold on a large GPU (its automatic segments there)."""
    p = p.reduced.inner if p.reduced is not None else p
    plan = segments.plan(p.settings, p.orientations, p.input_size, 2 ** 31 - 1, segments.TARGET_INVOCATIONS)
    return segments.checkpoint_bytes(plan.count, p.settings.stack_capacity) if plan.segmented else 0
