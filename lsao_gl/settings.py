"""Settings of the LSAO pass: one frozen, validated struct plus named presets."""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

FALLOFFS = ("inverse_square", "quadratic")
ESTIMATORS = ("paper", "horizon", "cosine")
OCCLUDER_MODES = ("largest", "stack")
THICKNESS_MODES = ("absolute", "relative")
MAX_DIRECTIONS = 64
WHOLE_LINES = 8192    # a segment_length no line exceeds (the size limit): one invocation per line
INTERLEAVES = (1, 2, 4)
RESOLUTIONS = (1.0, 0.5, 0.25)
MAX_STRENGTH = 8.0
# The fields that take one of a few names (the CLI and the viewer offer these).
SETTING_CHOICES = {"falloff": FALLOFFS, "estimator": ESTIMATORS, "occluders": OCCLUDER_MODES,
                   "thickness_mode": THICKNESS_MODES}


@dataclass(frozen=True)
class Settings:
    """What the pass computes. Every field is validated on construction.

    directions: K, the number of sweep directions (K/2 line orientations, each swept both
        ways); even, 2..64.
    radius: R of the falloff, in view-space units (the units of the app's view matrix).
    falloff: ``"inverse_square"`` F(d) = R^2 / (R^2 + d^2) (the paper's, F(R) = 1/2) or
        ``"quadratic"`` F(d) = max(0, 1 - (d/R)^2) (finite support, as HBAO/GTAO).
    line_spacing: distance between neighbouring lines in pixels, measured along the line's
        minor axis; 1 makes every pixel a sample of exactly one line per orientation. 1..8.
    sample_spacing: distance between samples along a line in pixels (major axis); integer 1..8.
    guard_band: texels on each side by which the depth input is larger than the output; they
        warm up the occluder stacks but receive nothing.
    stack_capacity: polyline vertices kept per line in ``"stack"`` mode, occluders in
        ``"largest"`` mode (a ring: on overflow the oldest is dropped). 2..64. A straight run
        of surface is one vertex, so planes cost one entry; curved surfaces one per ~35
        degrees of turn (the sweep's STRAIGHT_SINE).
    estimator: how a slice's horizons become obscurance. ``"paper"``: depth only, the paper's
        fixed tangent (-0.85), normals ignored. ``"horizon"``: the receiver's tangent in the
        slice, sin h - sin t (as HBAO). ``"cosine"``: the cosine-weighted slice integral with
        the projected normal (as GTAO), exact per slice for its horizons. The last two use the
        app's normals, or normals reconstructed from depth when none are given.
    occluders: ``"largest"``: the paper's stack (pop what the entry below dominates), its top
        only (O(1)). ``"stack"``: the stack holds the polyline of the surface already swept,
        nothing popped; every vertex that rises above the horizon so far covers the directions
        between, each direction weighted by the falloff at its exact hit on the straight piece
        leading to the vertex (at the vertex itself across a depth discontinuity).
    segment_length: samples each sweep invocation walks along a line; a line of n samples is
        ceil(n / segment_length) invocations. Exact at any length: the stack each segment
        starts from is built by a light state stage over the whole line (the upkeep alone),
        so the length sets only the parallelism and a little overhead. 0 (default):
        automatic, as many invocations as fill the device (lsao_gl.segments.target_invocations:
        about 2^18 on a GPU, the resident threads of a large current one, segments of at
        least 64 samples; a few workgroups per core on a CPU renderer, where whole lines
        already fill it). ``WHOLE_LINES`` (8192), or any length no
        line exceeds: one invocation per line and no state stage, the paper's sweep.
    thickness: the slab thickness the sweep assumes behind every depth sample (``inf``, the
        default: the depth buffer's infinite thickness, compiled out). The polyline of a line
        then breaks where the next sample lies more than this behind or in front of the last
        along its view ray, unless the slope of that sample's surface to the ray explains the
        step (``constants.GRAZING_SLOPE``: a continuous surface seen at a grazing angle makes
        such steps), so a thin occluder no longer joins the surface far behind it into one
        solid. Without normals (the paper's estimator) the depth alone decides. Half the
        radius is a good start (docs/lighting.md). Needs ``occluders="stack"``. >= 0.
    thickness_mode: ``"absolute"`` (view-space units) or ``"relative"`` (a fraction of the
        sample's distance to the eye; orthographic: of its depth).
    bent_normals: also output :attr:`LSAOPass.bent_normals` (RGBA16F: xyz the view-space unit
        mean unoccluded direction, falloff- and cosine-weighted, w = V) from the same slice
        integrals. Needs ``estimator="cosine"``.
    multi_bounce: also output :attr:`LSAOPass.multi_bounce` (RGBA16F: rgb = V after the GTAO
        paper's multi-bounce fit with the app's albedo, ``run(..., albedo=)``, w = V).
    specular_occlusion: also output :attr:`LSAOPass.specular_occlusion` (R16F) from the bent
        normal's visibility cone and the reflected view vector's cone for ``run(...,
        roughness=)`` (implies the bent-normal computation). Needs ``estimator="cosine"``.
    depth_tolerance: relative view-depth difference |1 - z2 / z| beyond which two texels are
        taken as different surfaces: a sample between them is not interpolated, and a gather
        tap's weight falls linearly to 0 at it.
    dense_occluders: with interleaved sets (``interleave`` > 1), also sweep the input texels
        between a set's receivers along each line, as occluders only (True: ``interleave``
        samples per receiver, so no surface detail between a cell's texels is missed by its
        set), or only the set's own receivers (False, the default: half the sweep's samples with
        2 x 2 sets, a quarter with 4 x 4; docs/benchmark.md gives what it costs in error).
    interleave: n, 1, 2 or 4. Each pixel of an n x n block gets the K directions rotated by
        its own fraction of 2 pi / K (its cell's sub-image is swept with them, the line work
        staying that of one set), and an edge-aware reconstruction merges the block: n^2 K
        directions without the K-fold spokes of one set. 1: one set, no reconstruction.
    strength: the exponent p of the output, V -> V^p (XeGTAO's final power, HBAO+'s power
        exponent): > 1 darkens the occluded parts, < 1 lightens them, sky and unoccluded
        surfaces stay 1. Applied once, after V is final, so bent normals' w, multi-bounce and
        specular occlusion all use the same V^p. 1 (default): V as computed, bit for bit (the
        stage that applies it does not run). (0, 8].
    resolution: the fraction of the output resolution per axis at which the sweep, the gather
        and the reconstruction run: 1 (full), 0.5 (half, the default: a quarter of their work) or
        0.25. Each block of input texels keeps its nearest surface (every other block its
        farthest within the depth tolerance), and an edge-aware upsample brings V back to the
        output size (lsao_gl.reduced). The guard band stays in output texels. Bent normals and
        specular occlusion need 1.
    block_merge: at a reduced resolution with 2 x 2 sets (the default), merge each pixel's
        direction set only with those of its own 2 x 2 block, at BLOCK_MERGE_WEIGHT each, in the
        gather (True, the default), instead of the reconstruction stage's tent over the 3 x 3
        neighbourhood (False). The upsample's tent already gives each set the same weight, so
        the merge there only smooths; the lighter one errs less and saves a stage, but K = 6
        streaks past the floor with it ("low" keeps the tent). Unused at full resolution (only
        the tent evens the sets out there) and at ``interleave`` 1 or 4.
    """

    directions: int = 8
    radius: float = 1.0
    falloff: str = "inverse_square"
    line_spacing: float = 1.0
    sample_spacing: int = 1
    guard_band: int = 0
    stack_capacity: int = 6
    depth_tolerance: float = 0.1
    estimator: str = "cosine"
    occluders: str = "stack"
    segment_length: int = 0
    interleave: int = 2
    dense_occluders: bool = False
    thickness: float = math.inf
    thickness_mode: str = "absolute"
    bent_normals: bool = False
    multi_bounce: bool = False
    specular_occlusion: bool = False
    strength: float = 1.0
    resolution: float = 0.5
    block_merge: bool = True

    def __post_init__(self) -> None:
        _check_int("directions", self.directions, 2, MAX_DIRECTIONS)
        if self.directions % 2:
            raise ValueError(f"directions must be even (K/2 orientations swept both ways), got {self.directions}")
        _check_float("radius", self.radius, 0.0, math.inf, low_open=True)
        if self.falloff not in FALLOFFS:
            raise ValueError(f"falloff must be one of {FALLOFFS}, got {self.falloff!r}")
        _check_float("line_spacing", self.line_spacing, 1.0, 8.0)
        _check_int("sample_spacing", self.sample_spacing, 1, 8)
        _check_int("guard_band", self.guard_band, 0, 4096)
        _check_int("stack_capacity", self.stack_capacity, 2, 64)
        _check_float("depth_tolerance", self.depth_tolerance, 0.0, 1.0, low_open=True)
        if self.estimator not in ESTIMATORS:
            raise ValueError(f"estimator must be one of {ESTIMATORS}, got {self.estimator!r}")
        if isinstance(self.interleave, bool) or self.interleave not in INTERLEAVES:
            raise ValueError(f"interleave must be one of {INTERLEAVES}, got {self.interleave!r}")
        if self.occluders not in OCCLUDER_MODES:
            raise ValueError(f"occluders must be one of {OCCLUDER_MODES}, got {self.occluders!r}")
        _check_int("segment_length", self.segment_length, 0, WHOLE_LINES)
        _check_float("strength", self.strength, 0.0, MAX_STRENGTH, low_open=True)
        _check_float("thickness", self.thickness, 0.0, math.inf, allow_inf=True)
        if self.thickness_mode not in THICKNESS_MODES:
            raise ValueError(f"thickness_mode must be one of {THICKNESS_MODES}, got {self.thickness_mode!r}")
        if self.has_thickness and self.occluders != "stack":
            raise ValueError("thickness needs occluders='stack' (the largest mode keeps no polyline to break)")
        for name in ("dense_occluders", "bent_normals", "multi_bounce", "specular_occlusion", "block_merge"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if isinstance(self.resolution, bool) or self.resolution not in RESOLUTIONS:
            raise ValueError(f"resolution must be one of {RESOLUTIONS}, got {self.resolution!r}")
        if self.computes_bent_normals and self.resolution != 1.0:
            raise ValueError("bent_normals and specular_occlusion need resolution=1.0 (the upsample carries V "
                             f"only), got resolution={self.resolution}")
        if self.computes_bent_normals and self.estimator != "cosine":
            raise ValueError("bent_normals and specular_occlusion need estimator='cosine' (the cosine-weighted "
                             f"slice integral), got {self.estimator!r}")

    @property
    def has_thickness(self) -> bool:
        """Whether the thickness prior is on (a finite ``thickness``)."""
        return not math.isinf(self.thickness)

    @property
    def computes_bent_normals(self) -> bool:
        """Whether the sweep integrates the bent normal (asked for, or for specular occlusion)."""
        return self.bent_normals or self.specular_occlusion

    @property
    def samples_per_receiver(self) -> int:
        """Samples each line walks per receiver: the input texels between two receivers of a
        set with ``dense_occluders``, else the receiver alone."""
        return self.interleave if self.dense_occluders else 1

    @property
    def reduction(self) -> int:
        """Input texels per axis of one reduced-resolution texel (1 / resolution)."""
        return round(1.0 / self.resolution)

    @property
    def orientation_count(self) -> int:
        return self.directions // 2

    def replace(self, **changes) -> "Settings":
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"unknown setting(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)

    @classmethod
    def preset(cls, name: str, **overrides) -> "Settings":
        """Named quality levels: ``fast`` (a quarter of the resolution), ``low``, ``medium`` (the
        default), ``high``, ``ultra`` (half resolution; for small outputs, about 640x360 and
        below, ``resolution=1.0`` lowers the error more than any of them). The paper's algorithm
        is not one of them (its spokes and streaks exceed every preset's floor): ``PAPER_ALGORITHM``."""
        if name == "paper":
            raise ValueError("'paper' is not a preset (the paper's algorithm shows spokes and grazing streaks that "
                             "no preset has): use lsao_gl.Settings(**lsao_gl.PAPER_ALGORITHM)")
        try:
            base = PRESETS[name]
        except KeyError:
            raise ValueError(f"unknown preset {name!r}; choose from {sorted(PRESETS)}") from None
        return cls(**{**base, **overrides})


# Chosen on the frontier of docs/benchmark.md (1280x720: time against ray-traced error, both bench
# scenes) and checked on docs/accuracy.md's scenes, within the floors of docs/spokes.md (every
# preset) and docs/stability.md (the default); the measurements are in docs/measurements.md.
# Every preset sweeps at half resolution or less: at 1280x720 full resolution measured no lower
# error than half resolution with a stack of 16 ("high"), for 2.4x to 3.2x its time; it lowers
# the error only at small outputs (320x180: 0.49x to 0.60x on three scenes), where resolution=1.0 is worth its cost
# ("Resolution against output size").
# "medium" (the Settings defaults) is K = 8 in 2x2 sets, a stack of 6, receivers only, the block
# merge: against the stack of 8 and the tent it walks 0.8x the vertices and runs no
# reconstruction (the frame 0.90x to 0.93x its time), errs 1 % to 6 % less at 320x180 and
# streaks 0.0022 (the default's floor 0.0025) for a flicker of 0.0026 (floor 0.0027); a stack of 5
# streaks 0.0036. K = 6 ("low") errs as it does and flickers 0.0026, but streaks 0.0026 at
# pitch 30 with the tent and any stack of 10 or more, 0.0031 with the block merge: "low" keeps
# the tent (within the 0.003 of a preset), at about the default's time ("Why the default keeps
# K = 8"). "fast" keeps the tent too: a quarter resolution streaks 0.0030 with the block merge,
# 0.0023 with the tent. "high" is medium with a stack of 16 and "ultra" adds K = 12 (streaks 0.0022 and
# 0.0017, stability 0.0026 and 0.0025).
PRESETS = {
    "fast": dict(resolution=0.25, block_merge=False),
    "low": dict(directions=6, stack_capacity=10, block_merge=False),
    "medium": dict(),
    "high": dict(stack_capacity=16),
    "ultra": dict(directions=12, stack_capacity=16),
}

# The paper's algorithm (Timonen 2013: one set of K = 16 directions at full resolution, depth
# only, the largest occluder), for comparisons: a reference, not a preset. Its one set of
# directions shows star spokes and grazing streaks (docs/spokes.md: 0.009 and 0.008 against the
# presets' floors of 0.005 and 0.003).
PAPER_ALGORITHM = dict(resolution=1.0, directions=16, estimator="paper", occluders="largest", interleave=1,
                       stack_capacity=16)


def make_settings(settings: Settings | Mapping | None = None, **overrides) -> Settings:
    """Settings from an optional base plus keyword overrides (unknown names raise TypeError).
    The base may also be a mapping of fields, such as a preset's overrides (``PRESETS["low"]``)."""
    if isinstance(settings, Mapping):
        settings = Settings().replace(**settings)
    elif settings is not None and not isinstance(settings, Settings):
        raise TypeError(f"settings must be a lsao_gl.Settings (a preset: Settings.preset(name)) or a dict of "
                        f"settings, got {type(settings).__name__}")
    return (settings or Settings()).replace(**overrides) if overrides else (settings or Settings())


def _check_int(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, int):
        if not (hasattr(value, "__index__") and not isinstance(value, bool)):
            raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
        value = value.__index__()
    if not low <= value <= high:
        raise ValueError(f"{name} must be in [{low}, {high}], got {value}")


def _check_float(name, value, low, high, low_open=False, allow_inf=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise TypeError(f"{name} must be a number, got {type(value).__name__}")
    value = float(value)
    if allow_inf and value == math.inf:
        return
    # one range in every message: an open upper end where inf itself is refused
    if not math.isfinite(value) or value < low or (low_open and value <= low) or value > high:
        close = ")" if high == math.inf and not allow_inf else "]"
        raise ValueError(f"{name} must be in {'(' if low_open else '['}{low}, {high}{close}, got {value}")
