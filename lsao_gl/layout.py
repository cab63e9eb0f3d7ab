"""The line layout shared by the shaders and the numpy reference, in exact integer arithmetic.

Direction sets: with ``interleave`` n the input's texels fall into n x n cells (texel (x, y) is
in cell (x mod n, y mod n)); each cell is a sub-image swept with its own set of K/2
orientations, rotated by rank / n^2 of the angle between two orientations (rank from
:func:`interleave_order`), so that an n x n block of pixels sees n^2 K directions. n = 1 is one
set over the whole input.

Orientation i of a set has angle pi * (i + offset) / (K/2). Its lines run along the major axis
(x when |cos| >= |sin|, else y) of its sub-image; line j passes the sub-image minor coordinate
(j*L + M*u + B) / 2^16 at major coordinate u, and its receiver at u is the sub-image texel
floor((j*L + M*u + B) / 2^16). L (line spacing), M (slope) and B (offset, with the +0.5 of
rounding) are 16.16 fixed point, so the GPU and numpy visit exactly the same texels. Receivers
sit at u = k * sample_spacing + phase, phase = anchor mod sample_spacing; between two receivers
the line is also sampled, as occluders only, every sample_spacing input texels (n - 1 samples).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .constants import FIX_ONE

HALF = FIX_ONE // 2

ORIENTATION_DTYPE = np.dtype([("layout", "<i4", 4), ("extent", "<i4", 4), ("direction", "<f4", 4),
                              ("cell", "<i4", 4)])


def interleave_order(n: int) -> np.ndarray:
    """(n, n) ranks 0..n*n-1 over an n x n block (n = 1, 2, 4), indexed [y, x]: the
    ordered-dither (Bayer) matrix, so that neighbouring pixels get well separated rotations."""
    m = np.zeros((1, 1), dtype=np.int64)
    while m.shape[0] < n:
        m = np.block([[4 * m, 4 * m + 2], [4 * m + 3, 4 * m + 1]])
    return m


def sub_size(input_size, cell, interleave: int) -> tuple:
    """(width, height) in texels of the sub-image of ``cell`` = (x, y)."""
    return tuple((v - c + interleave - 1) // interleave for v, c in zip(input_size, cell))


def fixed_minor(o: "Orientation", line, step, interleave: int):
    """Input-texel minor coordinate, 16.16 with the rounding half, of ``line`` at ``step``
    input texels along its major axis from its cell's first texel (step = n * u at a
    receiver). Integer numpy arrays or ints; glsl/core/lines.glsl line_position."""
    sub = line * o.spacing + o.base + (o.slope * step) // interleave
    cell_minor = o.cell[1] if o.axis == 0 else o.cell[0]
    return interleave * (sub - HALF) + cell_minor * FIX_ONE + HALF


@dataclass(frozen=True)
class Orientation:
    angle: float          # radians, in [0, pi)
    axis: int             # 0: x-major, 1: y-major
    slope: int            # M, minor texels per major texel, 16.16
    spacing: int          # L, 16.16
    base: int             # B, 16.16 (includes the rounding half)
    line_count: int
    first_line: int       # global index of line 0 (lines of all orientations are numbered in turn)
    step: tuple           # forward step between receivers in input texels (x, y)
    cell: tuple = (0, 0)  # the sub-image: input texels (cell_x + n * x, cell_y + n * y), n = interleave
    sample_phase: int = 0  # receivers at sub-image major u = k * sample_spacing + sample_phase
    slot: int = 0          # index within its direction set: the record's slot

    def row(self, line, u):
        """Minor texel coordinate of `line` at major coordinate `u` (numpy or int)."""
        return (line * self.spacing + self.slope * u + self.base) // FIX_ONE

    def samples(self, line: int, major_size: int, minor_size: int, sample_spacing: int, phase: int = 0):
        """Inclusive range (k_lo, k_hi) of sample indices (u = k * sample_spacing + phase)
        inside the input; empty if lo > hi."""
        return self.samples_within(line, (0, 0), (major_size - 1, minor_size - 1), sample_spacing, phase)

    def samples_within(self, line: int, lo, hi, sample_spacing: int, phase: int = 0):
        """Inclusive range (k_lo, k_hi) of sample indices whose texel lies in the sub-image
        texels ``lo`` to ``hi`` (inclusive, each (major, minor)); empty if k_lo > k_hi
        (glsl/core/lines.glsl samples_within)."""
        c = line * self.spacing + self.base
        u_lo, u_hi = lo[0], hi[0]
        bottom, top = lo[1] * FIX_ONE, (hi[1] + 1) * FIX_ONE
        m = self.slope
        if m > 0:
            u_lo = max(u_lo, (bottom - c + m - 1) // m)
            u_hi = min(u_hi, (top - 1 - c) // m)
        elif m < 0:
            u_lo = max(u_lo, (c - top - m) // -m)
            u_hi = min(u_hi, (c - bottom) // -m)
        elif not bottom <= c < top:
            return 1, 0
        s = sample_spacing
        return (u_lo - phase + s - 1) // s, (u_hi - phase) // s

    def output_samples(self, line: int, guard: int, output_size, sample_spacing: int, interleave: int):
        """The receivers of ``line`` inside the output (input texels ``guard`` to ``guard +
        output_size - 1`` per axis): :meth:`samples_within` over the sub-image's part of it
        (glsl/core/lines.glsl output_samples). The sweep walks forward to the last of them and
        backward to the first: past them only the guard band's stack upkeep would remain."""
        n = interleave
        lo = [-((self.cell[a] - guard) // n) for a in (0, 1)]                       # ceil((g - cell) / n)
        hi = [(guard + output_size[a] - 1 - self.cell[a]) // n for a in (0, 1)]
        if self.axis == 1:
            lo, hi = lo[::-1], hi[::-1]
        return self.samples_within(line, lo, hi, sample_spacing, self.sample_phase)


def orientations(directions: int, line_spacing: float, sample_spacing: int, input_size, origin: int = 0,
                 interleave: int = 1, rotation: float = 0.0) -> list:
    """The orientations of every direction set (see the module docstring) for an input of
    (width, height) texels, set by set (cells in row order). ``rotation`` turns every set by a
    further fraction of the angle between two orientations (the per-frame rotation). The
    lattice of each cell's lines and receivers is anchored at its first texel at or after
    input texel (origin, origin) -- the output's first pixel -- so that a guard band adds
    lines around the output without moving the ones through it."""
    width, height = input_size
    count = directions // 2
    n = interleave
    ranks = interleave_order(n)
    spacing = int(round(line_spacing * FIX_ONE))
    result, first = [], 0
    for cell_y in range(n):
        for cell_x in range(n):
            sub = sub_size(input_size, (cell_x, cell_y), n)
            anchor = ((origin - cell_x + n - 1) // n, (origin - cell_y + n - 1) // n)
            offset = ranks[cell_y, cell_x] / (n * n) + rotation
            for i in range(count):
                angle = math.pi * (i + offset) / count
                c, s = math.cos(angle), math.sin(angle)
                axis = 0 if abs(c) >= abs(s) - 1e-12 else 1
                ratio = s / c if axis == 0 else c / s
                slope = int(round(ratio * FIX_ONE))
                major, minor = sub if axis == 0 else sub[::-1]
                o_major, o_minor = anchor if axis == 0 else anchor[::-1]
                reach = slope * (major - 1)
                c0 = HALF + o_minor * FIX_ONE - slope * o_major                    # line 0 passes the anchor
                j_min = -((c0 + max(0, reach)) // spacing)                        # ceil(-(c0+max)/L)
                j_max = -(-(minor * FIX_ONE - c0 - min(0, reach)) // spacing) - 1  # ceil(...) - 1
                line_count = max(0, j_max - j_min + 1)
                step_minor = n * sample_spacing * slope / FIX_ONE
                step = (n * sample_spacing, step_minor) if axis == 0 else (step_minor, n * sample_spacing)
                result.append(Orientation(angle % math.pi, axis, slope, spacing, j_min * spacing + c0, line_count,
                                          first, step, (cell_x, cell_y), o_major % sample_spacing, i))
                first += line_count
    return result


def pack(orients: list) -> bytes:
    """The std430 `Orientation` array of glsl/core/lines.glsl."""
    a = np.zeros(len(orients), ORIENTATION_DTYPE)
    for i, o in enumerate(orients):
        a[i]["layout"] = (o.axis, o.slope, o.spacing, o.base)
        a[i]["extent"] = (o.line_count, o.first_line, 0, 0)
        a[i]["direction"] = (o.step[0], o.step[1], 0.0, 0.0)
        a[i]["cell"] = (o.cell[0], o.cell[1], o.sample_phase, o.slot)
    return a.tobytes()


def total_lines(orients: list) -> int:
    return sum(o.line_count for o in orients)


def line_sample_counts(orients: list, input_size, sample_spacing: int, interleave: int = 1) -> np.ndarray:
    """Receivers on every line (int64, in global line order): the lengths of
    :meth:`Orientation.samples`' ranges over each line's sub-image, for all lines at once."""
    counts = []
    for o in orients:
        width, height = sub_size(input_size, o.cell, interleave)
        phase = o.sample_phase
        major, minor = (width, height) if o.axis == 0 else (height, width)
        c = np.arange(o.line_count, dtype=np.int64) * o.spacing + o.base
        lo, hi = np.zeros_like(c), np.full_like(c, major - 1)
        top = minor * FIX_ONE
        m = o.slope
        if m > 0:
            lo = np.maximum(lo, (-c + m - 1) // m)
            hi = np.minimum(hi, (top - 1 - c) // m)
        elif m < 0:
            lo = np.maximum(lo, (c - top - m) // -m)
            hi = np.minimum(hi, c // -m)
        else:
            hi = np.where((c >= 0) & (c < top), hi, -1)
        s = sample_spacing
        counts.append(np.maximum((hi - phase) // s - (lo - phase + s - 1) // s + 1, 0))
    return np.concatenate(counts)
