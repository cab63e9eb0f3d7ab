"""How the sweep splits its lines into invocations (glsl/core/sweep.comp).

A line of n samples becomes ceil(n / length) segments, each swept (forward, then backward) by
one invocation. The stack a segment starts from is built beforehand by a state stage (one
invocation per line and direction) that runs only the stack's upkeep -- which never reads a
receiver's result -- and stores a checkpoint at every segment boundary. The segments therefore
compute exactly what one invocation per line computes; the length only sets the parallelism.

Buffers (all int32 / float32, std430):
  segments:    ivec2 [total lines + segment count]. Entry j < total lines: (first checkpoint
               item, segment count) of global line j; entry total lines + i: (global line,
               segment index) of launched invocation i. Invocations go orientation by
               orientation, segment index outer and line inner, so that neighbouring
               invocations sweep neighbouring texels (coherent SIMD lanes and cache lines).
  checkpoints: vec4 [2 directions x (capacity + 1) slots x segment count]: slot 0 holds the
               stack's count, slots 1..count its live vertices from the top down.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from . import layout
from .settings import Settings

# What segment_length = 0 aims for on a GPU: about an H100's resident threads (132 SMs x 2,048 =
# 270k) -- a GPU holding fewer still runs them at full occupancy, in waves.
TARGET_INVOCATIONS = 1 << 18
# On a CPU renderer (llvmpipe: one thread per core, a workgroup of 64 invocations at a time) a
# few workgroups per core already fill it and balance the lines' unequal lengths; more
# invocations only add the state stage and the checkpoints. Whole lines nearly always do.
CPU_INVOCATIONS_PER_CORE = 8 * 64
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swiftshader")
# ... without making segments so short that their checkpoints outweigh their samples.
MIN_SEGMENT_LENGTH = 64
CHECKPOINT_DIRECTIONS = 2


def is_software_renderer(info: dict) -> bool:
    """Whether a context's ``ctx.info`` names a CPU rasterizer (Mesa llvmpipe/softpipe, SwiftShader)."""
    return any(name in info.get("GL_RENDERER", "").lower() for name in SOFTWARE_RENDERERS)


def target_invocations(info: dict) -> int:
    """How many sweep invocations fill the device of ``ctx.info``: the cores' workgroups of a
    CPU renderer (:data:`CPU_INVOCATIONS_PER_CORE` per core), else a large GPU's resident
    threads (:data:`TARGET_INVOCATIONS`)."""
    if is_software_renderer(info):
        return CPU_INVOCATIONS_PER_CORE * (os.cpu_count() or 1)
    return TARGET_INVOCATIONS


def min_segment_length(settings: Settings) -> int:
    """The shortest automatic segment, in receivers: MIN_SEGMENT_LENGTH samples walked (a
    receiver of interleaved sets with dense occluders walks ``interleave`` samples, the input
    texels between)."""
    return -(-MIN_SEGMENT_LENGTH // settings.samples_per_receiver)


def checkpoint_bytes(segment_count: int, stack_capacity: int) -> int:
    """Size of the checkpoint buffer for ``segment_count`` segments."""
    return 16 * CHECKPOINT_DIRECTIONS * (stack_capacity + 1) * segment_count


@dataclass(frozen=True)
class SegmentPlan:
    """The sweep's segments for one layout: ``length`` samples each (the last of a line
    shorter), ``count`` of them; ``segmented`` is False when every line is one segment (no
    state stage, no checkpoints: the paper's one invocation per line)."""

    length: int
    line_samples: np.ndarray      # int64 per global line
    line_segments: np.ndarray     # int64 per global line: ceil(samples / length)
    orientations: tuple

    @property
    def count(self) -> int:
        return int(self.line_segments.sum())

    @property
    def segmented(self) -> bool:
        return bool(self.line_segments.max(initial=0) > 1)

    def stored_checkpoints(self) -> np.ndarray:
        """bool [2, count]: the (direction, item) checkpoints the state stage writes (a line's
        first segment starts its forward walk empty, its last its backward walk)."""
        n = self.line_segments
        index = np.arange(self.count) - np.repeat(np.cumsum(n) - n, n)
        return np.stack([index > 0, index < np.repeat(n, n) - 1])

    def table(self) -> np.ndarray:
        """The ``segments`` buffer (see the module docstring), int32 pairs."""
        n = self.line_segments
        first = np.cumsum(n) - n
        line = np.repeat(np.arange(len(n)), n)
        index = np.arange(self.count) - np.repeat(first, n)
        orientation = np.repeat(np.concatenate([np.full(o.line_count, i) for i, o in enumerate(self.orientations)]), n)
        launch = np.lexsort((line, index, orientation))
        per_line = np.stack([first, n], -1)
        launched = np.stack([line[launch], index[launch]], -1)
        return np.concatenate([per_line, launched]).astype("<i4")


def plan(settings: Settings, orientations: list, input_size, max_checkpoint_bytes: int,
         target: int = TARGET_INVOCATIONS) -> SegmentPlan:
    """The segments for ``settings.segment_length``, within a checkpoint buffer of
    ``max_checkpoint_bytes`` (the context's GL_MAX_SHADER_STORAGE_BLOCK_SIZE).

    0 (automatic): segments only where the lines alone would leave the device idle. The
    length is the line samples divided by ``target`` (the invocations that fill the device,
    :func:`target_invocations`), at least :func:`min_segment_length`; when that is longer than
    every line, each line is one invocation (no state stage, no checkpoints)."""
    s = settings
    samples = layout.line_sample_counts(orientations, input_size, s.sample_spacing, s.interleave)
    longest = max(1, int(samples.max(initial=1)))

    def segments(length: int) -> np.ndarray:
        return -(-samples // length)

    def fits(length: int) -> bool:
        n = segments(length)
        return n.max(initial=0) <= 1 or checkpoint_bytes(int(n.sum()), s.stack_capacity) <= max_checkpoint_bytes

    if s.segment_length:
        length = s.segment_length
        if not fits(length):
            need = checkpoint_bytes(int(segments(length).sum()), s.stack_capacity)
            raise ValueError(f"segment_length {length} needs {need / 2**20:.0f} MiB of sweep checkpoints, more than "
                             f"this context's shader storage block limit of {max_checkpoint_bytes / 2**20:.0f} MiB: "
                             f"use longer segments, or 0 (automatic)")
    else:
        length = max(min_segment_length(s), math.ceil(int(samples.sum()) / target))
        if not fits(length):    # the shortest length that fits (the count falls as the length grows)
            lo, hi = length, max(length, longest)
            while lo < hi:
                mid = (lo + hi) // 2
                lo, hi = (lo, mid) if fits(mid) else (mid + 1, hi)
            length = lo
    return SegmentPlan(min(length, longest), samples, segments(length), tuple(orientations))
