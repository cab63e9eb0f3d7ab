"""The shaders against the float64 numpy implementation of the same algorithm."""
import numpy as np
import pytest

import lsao_gl
from lsao_gl.testing import analytic, numpy_twin
from lsao_gl.projection import orthographic, with_guard_band

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")

CASES = [
    dict(),
    dict(directions=4),
    dict(directions=10, radius=2.0),
    dict(falloff="quadratic", radius=0.8),
    dict(line_spacing=2.0, sample_spacing=2),
    dict(line_spacing=1.5, sample_spacing=3, directions=6),
    dict(stack_capacity=2),
    dict(directions=64, stack_capacity=64),
    dict(estimator="paper", occluders="largest"),
    dict(estimator="paper", occluders="stack"),
    dict(estimator="horizon", occluders="largest"),
    dict(estimator="horizon", occluders="stack"),
    dict(falloff="quadratic", radius=0.3, stack_capacity=4),   # the far-hit cap at finite support
    dict(estimator="cosine", occluders="largest"),
    dict(estimator="cosine", occluders="stack", stack_capacity=8),
    # the twin sweeps whole lines: the default segments (64 samples here) above, the shortest
    # and none at all here
    dict(segment_length=1, estimator="paper", occluders="largest", stack_capacity=3),
    dict(segment_length=8192),
    dict(interleave=1),                                         # one direction set, no reconstruction
    dict(interleave=1, estimator="horizon", occluders="largest"),
    dict(interleave=4, directions=4),
    dict(interleave=4, sample_spacing=2, line_spacing=1.5),
    dict(dense_occluders=False),                                # receivers only
    dict(interleave=4, dense_occluders=False, sample_spacing=2),
]


def _compare(frame, ctx, use_normals=False, **settings):
    s = lsao_gl.Settings(**settings)
    normals = frame.normals if use_normals else None
    gpu = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=normals, ctx=ctx, **settings)
    view_z = numpy_twin.linearize(frame.depth, frame.projection)
    ref = numpy_twin.reference_obscurance(view_z, frame.projection, s, normals=normals)
    return gpu, ref


# Every case runs with the app's normals; with normals reconstructed from depth too where the
# settings change how receivers use normals (estimators, occluder modes, falloffs, one set). The
# layout's cases (spacings, segments, capacities, sets, K = 64: the slowest by far) sweep and
# gather the same way with either source.
LAYOUT_KEYS = {"directions", "line_spacing", "sample_spacing", "stack_capacity", "segment_length", "dense_occluders"}
PAIRS = [(c, n) for n in (False, True) for c in CASES
         if n or not (LAYOUT_KEYS & set(c) or c.get("interleave") == 4)]


@pytest.mark.parametrize("settings,use_normals", PAIRS,
                         ids=[f"{'normals' if n else 'depth'}-{c}" for c, n in PAIRS])
def test_shader_matches_reference(ctx, demo_frame, settings, use_normals):
    gpu, ref = _compare(demo_frame, ctx, use_normals, **settings)
    assert gpu.shape == ref.shape
    diff = np.abs(gpu - ref)
    # float32 vs float64: measured max 8e-5 over every case here (cosine's acos is the largest
    # term). A flipped stack decision (a float32 near-tie) could move a rare pixel more: bound
    # their share, and the size at ~12x the measured worst.
    assert np.mean(diff > 1e-4) < 0.002
    assert diff.max() < 1e-3
    assert ref.min() < 0.9   # the scene is non-trivial: something is occluded


@pytest.mark.parametrize("g, extra", [(6, {}), (5, dict(sample_spacing=2, line_spacing=1.5))])
def test_guard_band_matches_reference(ctx, g, extra):
    size = (64, 48)
    cam = analytic.default_camera(size)
    wide = analytic.Camera(cam.view, with_guard_band(cam.projection, size, g))
    frame = analytic.demo_scene().render(wide, (size[0] + 2 * g, size[1] + 2 * g))
    gpu, ref = _compare(frame, ctx, guard_band=g, **extra)
    assert gpu.shape == (size[1], size[0])
    assert np.abs(gpu - ref).max() < 1e-4


@pytest.mark.parametrize("interleave", [2, 4])
def test_odd_sizes_match_reference(ctx, interleave):
    """Sizes that the reconstruction's blocks (RECONSTRUCT_BLOCKS) do not divide: the last
    column and row of blocks are partial, their windows clamped at the edges."""
    size = (61, 37)
    frame = analytic.demo_scene().render(analytic.default_camera(size), size)
    gpu, ref = _compare(frame, ctx, True, interleave=interleave, resolution=1.0)
    assert gpu.shape == (size[1], size[0])
    assert np.abs(gpu - ref).max() < 1e-4
    assert ref.min() < 0.9


def test_orthographic_matches_reference(ctx):
    size = (64, 48)
    cam = analytic.Camera(analytic.look_at((0, 2.0, 3.0), (0, 0.5, -2.0)), orthographic(2.5, 64 / 48, 0.1, 20))
    frame = analytic.demo_scene().render(cam, size)
    gpu, ref = _compare(frame, ctx, True)
    assert np.abs(gpu - ref).max() < 1e-4
    assert ref.min() < 0.9


def test_layout_covers_every_texel_once():
    from lsao_gl.layout import orientations
    w, h = 37, 23
    for o in orientations(16, 1.0, 1, (w, h)):
        hits = np.zeros((h, w), int)
        major, minor = (w, h) if o.axis == 0 else (h, w)
        for line in range(o.line_count):
            lo, hi = o.samples(line, major, minor, 1)
            for k in range(lo, hi + 1):
                r = o.row(line, k)
                x, y = (k, r) if o.axis == 0 else (r, k)
                hits[y, x] += 1
        assert (hits == 1).all(), o


def test_layout_sample_ranges_are_exact():
    from lsao_gl.layout import orientations
    w, h = 29, 41
    for o in orientations(12, 1.5, 2, (w, h)):
        major, minor = (w, h) if o.axis == 0 else (h, w)
        for line in range(o.line_count):
            inside = [k for k in range(0, major, 1) if k * 2 < major and 0 <= o.row(line, k * 2) < minor]
            lo, hi = o.samples(line, major, minor, 2)
            assert (list(range(lo, hi + 1)) == inside), (o, line)


@pytest.mark.parametrize("frame_number", [1, 7])
def test_turned_frames_match_reference(ctx, demo_frame, frame_number):
    """run(frame=n) turns the direction sets; the twin turned by the same fraction agrees."""
    from lsao_gl.lsao_pass import LSAOPass, frame_rotation
    f = demo_frame
    size = f.depth.shape[::-1]
    depth = ctx.texture(size, 1, f.depth.tobytes(), dtype="f4")
    try:
        with LSAOPass(ctx, size) as p:
            p.run(depth, f.projection, linear_depth=False, frame=frame_number)
            gpu = p.read()
    finally:
        depth.release()
    s = lsao_gl.Settings()
    ref = numpy_twin.reference_obscurance(numpy_twin.linearize(f.depth, f.projection), f.projection, s,
                                          rotation=frame_rotation(frame_number, s.interleave))
    diff = np.abs(gpu - ref)
    assert np.mean(diff > 1e-4) < 0.002 and diff.max() < 1e-3


@pytest.mark.parametrize("interleave", [1, 2, 4])
def test_unit_spacing_lines_cover_every_texel_once(interleave):
    """What the gather's unit-spacing path relies on: at line and sample spacing 1, every texel
    of a set's sub-image is the receiver of exactly one line of each of its orientations."""
    from lsao_gl import layout
    for size, directions, rotation, origin in [((7, 5), 2, 0.0, 0), ((97, 61), 8, 0.37, 3), ((61, 97), 16, 0.0, 5),
                                               ((2, 9), 64, 0.9, 0), ((130, 40), 6, 0.13, 7)]:
        for o in layout.orientations(directions, 1.0, 1, size, origin, interleave, rotation):
            sub = layout.sub_size(size, o.cell, interleave)
            major, minor = sub if o.axis == 0 else sub[::-1]
            if major <= 0 or minor <= 0:
                continue
            rows = o.row(np.arange(o.line_count)[None, :], np.arange(major)[:, None])     # (major, lines)
            inside = (rows >= 0) & (rows < minor)
            assert (inside.sum(axis=1) == minor).all()
            assert all(len(np.unique(r[m])) == minor for r, m in zip(rows, inside))


def test_zero_normals_match_reference(ctx, demo_frame):
    """An app's normal texture with zero vectors in it (no normal there): the receivers there and
    the reconstruction's weights toward them (a packed texel marks them as having none) follow
    the twin's."""
    normals = np.array(demo_frame.normals, dtype=np.float32, copy=True)
    h, w = normals.shape[:2]
    normals[h // 2 - 3:h // 2 + 3, w // 3:w // 3 + 6] = 0.0
    normals[5:8, 10:40] = 0.0
    gpu = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, normals=normals, ctx=ctx)
    view_z = numpy_twin.linearize(demo_frame.depth, demo_frame.projection)
    ref = numpy_twin.reference_obscurance(view_z, demo_frame.projection, lsao_gl.Settings(), normals=normals)
    assert np.isfinite(gpu).all() and np.isfinite(ref).all()
    diff = np.abs(gpu - ref)
    assert np.mean(diff > 1e-4) < 0.002 and diff.max() < 1e-3, diff.max()


@pytest.mark.parametrize("size,source", [((64, 48), "app"), ((61, 37), "depth"), ((45, 26), "none")])
def test_block_merge_matches_reference(ctx, size, source):
    """The gather's 2 x 2 block merge (a pass followed by an upsample, Settings.block_merge):
    with the app's normals, normals from depth and none (the paper's estimator, depth only), at
    sizes whose last blocks are partial."""
    from lsao_gl.lsao_pass import LSAOPass
    frame = analytic.demo_scene().render(analytic.default_camera(size), size)
    estimator = "paper" if source == "none" else "cosine"
    s = lsao_gl.Settings(resolution=1.0, estimator=estimator)
    depth = ctx.texture(size, 1, frame.depth.tobytes(), dtype="f4")
    normals = ctx.texture(size, 3, frame.normals.astype(np.float32).tobytes(), dtype="f4") if source == "app" else None
    try:
        with LSAOPass(ctx, size, settings=s, upsampled=True) as p:
            assert p.merges_in_blocks and not p.reconstructs
            p.run(depth, frame.projection, normals, linear_depth=False)
            gpu = p.read()
            assert "reconstruct" not in p.dispatches
    finally:
        depth.release()
        if normals is not None:
            normals.release()
    view_z = numpy_twin.linearize(frame.depth, frame.projection)
    ref = numpy_twin.reference_obscurance(view_z, frame.projection, s, normals=frame.normals if source == "app" else None,
                                          upsampled=True)
    merged_with_the_tent = numpy_twin.reference_obscurance(view_z, frame.projection, s,
                                                           normals=frame.normals if source == "app" else None)
    diff = np.abs(gpu - ref)
    assert np.mean(diff > 1e-4) < 0.002 and diff.max() < 1e-3, diff.max()
    assert np.abs(ref - merged_with_the_tent).max() > 1e-2     # a merge of its own
    assert ref.min() < 0.9


def test_block_merge_only_before_an_upsample(ctx):
    """Full resolution (no upsample evens the sets out), block_merge=False and 4 x 4 sets keep the
    reconstruction stage; a reduced resolution's inner pass merges in blocks."""
    from lsao_gl.lsao_pass import LSAOPass
    with LSAOPass(ctx, (32, 24), resolution=1.0) as p:
        assert not p.merges_in_blocks and p.reconstructs
    with LSAOPass(ctx, (32, 24), resolution=0.5) as p:
        assert p.reduced.inner.merges_in_blocks and p.reduced.inner._unmerged is None
    for extra in (dict(block_merge=False), dict(interleave=4)):
        with LSAOPass(ctx, (32, 24), resolution=0.5, **extra) as p:
            assert not p.reduced.inner.merges_in_blocks and p.reduced.inner.reconstructs


def test_record_bands_hold_whole_blocks():
    from lsao_gl.lsao_pass import record_bands
    bands = record_bands(101, 1000, 3, 1000 * 17, step=2)
    assert len(bands) > 1
    assert all(b.start % 2 == 0 for b in bands)
    assert [b.start for b in bands[1:]] == [b.end for b in bands[:-1]] and bands[-1].end == 101
