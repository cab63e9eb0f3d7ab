"""Values shared by the host, the shaders and the float64 numpy twin, defined once.

Every program the :class:`~lsao_gl.shaders.ShaderLibrary` compiles gets these as ``#define``s
(:func:`glsl_defines`), so a shader cannot drift from Python: GLSL spells them ``SKY_Z``,
``BINDING_RECORDS``, ``IMAGE_VIEW_Z`` and so on.
"""
from __future__ import annotations

# ---- depth ---------------------------------------------------------------------------------
# Sky in the linear view-z buffer. Not near FLT_MAX: llvmpipe evaluates masked-off branches too,
# and 1 / 3e38 is a denormal (a micro-code assist per operation on x86); 1e30 keeps every such
# by-product normal or inf.
SKY_Z = 1.0e30
# A view z (or linear depth) whose magnitude reaches this, or NaN, is sky.
SKY_LIMIT = 1.0e29

# A radius to start from: this fraction of the diagonal of what the view shows (the renderer's
# framed objects, lsao_gl.render.Scene.default_radius; the visible surface, suggest_radius).
RADIUS_FRACTION = 0.06

# ---- sweep ---------------------------------------------------------------------------------
# The paper's fixed tangent of the depth-only estimator (sine of the tangent's elevation).
FIXED_TANGENT = -0.85
# A step whose direction differs from its piece's by less than this sine (~17.5 degrees) extends
# the piece: exact for planes; a curved surface becomes chords of ~35 degrees of turn (a sagitta
# of 5 % of the radius), so a stack of 6 holds the arc that 18 held with 0.1 (~6 degrees): the
# grazing streaks of the stack of 6 and the block merge 0.0022 (0.0028 with 0.2); the error at
# 320x180 within 2e-4 at half resolution, 7 % more on the Cornell box at full resolution.
STRAIGHT_SINE = 0.3
# With a thickness prior, a step deeper than the slab still continues the surface when it is at
# most this many times what the new sample's own slope to the view ray explains.
GRAZING_SLOPE = 3.0
# Two-point Gauss-Legendre node on [-1, 1] for a polyline piece's falloff integral.
GAUSS_NODE = 0.5773502691896258

# Three texels in a row are one plane when their successive steps of affine depth (1/z, or z
# orthographic) agree to this fraction: a line's sample then follows the plane (core/lines.glsl slope_toward).
PLANE_CONTINUITY = 0.05

# ---- reconstruction (interleaved direction sets) --------------------------------------------
# A neighbour farther than this fraction of the centre's view distance from the centre's
# tangent plane is another surface (about 0.6 degrees seen from the eye).
MERGE_PLANE_TOLERANCE = 0.01
# Normal agreement (cosine) over which a neighbour's weight rises from 0 to 1: ~37 to ~18 degrees.
MERGE_NORMAL_LO = 0.8
MERGE_NORMAL_HI = 0.95
# A pixel whose 8 adjacent same-surface neighbours weigh less than this (the centre weighs 1) is
# (in part) alone on its surface, a face one pixel wide: it blends in the neighbours its depth
# continues to.
MERGE_ALONE = 0.5
# The reconstruction's weights per axis (offsets -reach..reach) by interleave n: a tent one block
# wide, which gives each of the n x n sets the same total weight wherever it is centred.
MERGE_KERNELS = {2: (0.5, 1.0, 0.5), 4: (0.5, 1.0, 1.0, 1.0, 0.5)}
# Settings.block_merge: the weight of each other pixel of a pixel's 2 x 2 block (the centre 1),
# times the same surface agreement. The upsample's tent evens the sets out whatever it is; 0.1
# to 0.5 measured the same streaks within 0.0001, the flicker lowest at 0.175 to 0.25 (0.00265
# against 0.00276 with no merge and 0.00246 with the tent).
BLOCK_MERGE_WEIGHT = 0.25
# Pixels (x, y) that one reconstruction invocation merges, by interleave n: the window their
# kernels cover is loaded and decoded once, 16 texels for 4 pixels at n = 2 where one pixel
# loaded 9 (the stage 0.56x to 0.72x its CPU time; 4 x 2 and 2 x 4 gained no more), 30 for 2 at
# n = 4 (0.75x against one pixel; 2 x 2's 36 texels no longer unroll: 1.4x).
RECONSTRUCT_BLOCKS = {2: (2, 2), 4: (2, 1)}

# ---- reduced resolution (lsao_gl.reduced, glsl/core/upsample.comp) ---------------------------
# The upsample's tent reaches this many reduced texels either side (2 x UPSAMPLE_REACH taps per
# axis): wider than bilinear, so that a scene moving by a pixel does not flicker at the reduced
# grid's period, and a pixel beside a silhouette finds taps of its own surface.
UPSAMPLE_REACH = 2
# Cells of the reduced grid (x, y) that one upsample invocation takes, per reduction: their taps
# are loaded once. At half resolution 2 x 2 cells load 25 taps for 16 pixels (2 x 1: 20 for 8,
# one cell: 16 for 4); with the taps adding into every pixel in turn the stage takes 0.92x its
# CPU time with 2 x 1 (2 x 1 took 0.76x to 0.81x one cell's summing each pixel's taps in turn);
# at a quarter resolution a cell already holds 16 pixels.
UPSAMPLE_BLOCKS = {2: (2, 2), 4: (1, 1)}
# A tap's weight where no tap agrees with the pixel's surface: far below any agreeing weight.
UPSAMPLE_FALLBACK = 1.0e-6
# A reduced texel whose centre's ray meets its chosen texel's tangent plane outside the depths of
# the block's texels on it, by more than half their range plus this fraction of their distance,
# lies past the surface's edge (horizon, near plane, silhouette): sky.
EDGE_MARGIN = 1.0e-3

# ---- line layout ---------------------------------------------------------------------------
FIX_ONE = 1 << 16          # 16.16 fixed point of the line layout
MAX_SIZE = 8192            # texels per side: keeps every fixed-point expression inside int32

# ---- binding points ------------------------------------------------------------------------
# One table for the host's binds, the shaders' layout qualifiers and the GL state snapshot.
STORAGE_BINDINGS = {"RECORDS": 0, "ORIENTATIONS": 1, "NORMALS": 3, "AUX": 4, "SEGMENTS": 5,
                    "CHECKPOINTS": 6, "BENT_NORMALS": 8, "COUNTERS": 9}
TEXTURE_UNITS = {"INPUT": 1, "ALBEDO": 2, "ROUGHNESS": 3,   # the app's inputs, read through the pass's sampler
                 "DEPTH": 6,             # (the depth: for the whole run, beside the normals on INPUT)
                 "AUX": 4, "AUX2": 5}    # a pass's own intermediate textures (the peers' multi-stage passes)
# VIEW_Z: the pass's view z (core/view.glsl), read by every stage after the linearize; AUX*: a
# stage's intermediate images (AUX4, for the peers only, shares a unit that no peer binds).
IMAGE_UNITS = {"OUTPUT": 0, "BENT_NORMALS": 1, "MULTI_BOUNCE": 2, "SPECULAR": 3,
               "AUX": 4, "AUX2": 5, "AUX3": 6, "VIEW_Z": 7, "AUX4": 1}
UNIFORM_BLOCKS = {"FRAME": 0, "LINES": 1}   # per-run values (lsao_gl.uniform_block)


# ---- work counters (benchmarks: LSAOPass.count_work) ---------------------------------------
# What the sweep counts, per stage (glsl/core/sweep.comp COUNT_WORK): line samples through the
# stack's upkeep, sky receivers skipped, receivers evaluated, polyline vertices walked by them
# and those of them that rose above the horizon (the ones whose piece is integrated).
WORK_COUNTERS = ("samples", "sky_steps", "receivers", "vertices_walked", "vertices_rising")


def _literal(value) -> str:
    if isinstance(value, bool) or isinstance(value, int):
        return str(int(value))
    text = repr(float(value))
    return f"({text})" if text.startswith("-") else text


def glsl_float_array(values) -> str:
    """A GLSL array constructor, ``float[](...)``, of ``values``."""
    return "float[](" + ", ".join(_literal(v) for v in values) + ")"


def glsl_defines() -> dict:
    """The ``#define``s injected into every program: these constants and the binding table."""
    defines = {name: _literal(globals()[name]) for name in
               ("SKY_Z", "SKY_LIMIT", "FIXED_TANGENT", "STRAIGHT_SINE", "GRAZING_SLOPE", "GAUSS_NODE", "FIX_ONE",
                "PLANE_CONTINUITY", "MERGE_PLANE_TOLERANCE", "MERGE_NORMAL_LO", "MERGE_NORMAL_HI",
                "MERGE_ALONE", "BLOCK_MERGE_WEIGHT", "UPSAMPLE_REACH", "UPSAMPLE_FALLBACK", "EDGE_MARGIN")}
    for prefix, table in (("BINDING_", STORAGE_BINDINGS), ("UNIT_", TEXTURE_UNITS), ("IMAGE_", IMAGE_UNITS),
                          ("BLOCK_", UNIFORM_BLOCKS)):
        defines.update({prefix + name: str(value) for name, value in table.items()})
    defines["WORK_COUNTS"] = str(len(WORK_COUNTERS))
    defines.update({f"WORK_{name.upper()}": str(i) for i, name in enumerate(WORK_COUNTERS)})
    return defines
