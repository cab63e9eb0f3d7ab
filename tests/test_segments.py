"""The segmented sweep: its plan covers every sample once, it launches enough invocations to
fill a large GPU, and it computes what one invocation per line computes."""
import numpy as np
import pytest

import lsao_gl
from lsao_gl import layout, segments
from lsao_gl.projection import orthographic, perspective, with_guard_band
from lsao_gl.settings import WHOLE_LINES
from lsao_gl.testing import analytic

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")

# Equal up to float32 rounding: the state stage and the segments run the same arithmetic in the
# same order as the whole-line walk (measured: bit-identical on llvmpipe).
TOLERANCE = 1e-4


def _visibility(ctx, frame, use_normals=False, **settings):
    normals = frame.normals if use_normals else None
    return lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=normals, ctx=ctx, **settings)


def _segmented_and_whole(ctx, frame, length, use_normals=False, **settings):
    a = _visibility(ctx, frame, use_normals, segment_length=length, **settings)
    b = _visibility(ctx, frame, use_normals, segment_length=WHOLE_LINES, **settings)
    return a, b


# ---- the plan (no GL) ---------------------------------------------------------------------

@pytest.mark.parametrize("size, directions, line_spacing, sample_spacing, guard, length", [
    ((37, 23), 16, 1.0, 1, 0, 5), ((29, 41), 12, 1.5, 2, 3, 1), ((100, 7), 64, 3.3, 3, 2, 4),
    ((64, 48), 8, 1.0, 1, 0, 0)])
def test_plan_covers_every_sample_once(size, directions, line_spacing, sample_spacing, guard, length):
    s = lsao_gl.Settings(directions=directions, line_spacing=line_spacing, sample_spacing=sample_spacing,
                         guard_band=guard, segment_length=length)
    input_size = (size[0] + 2 * guard, size[1] + 2 * guard)
    orients = layout.orientations(directions, line_spacing, sample_spacing, input_size, guard, s.interleave)
    samples = layout.line_sample_counts(orients, input_size, sample_spacing, s.interleave)
    expected = []
    for o in orients:
        sub = layout.sub_size(input_size, o.cell, s.interleave)
        major, minor = sub if o.axis == 0 else sub[::-1]
        for j in range(o.line_count):
            lo, hi = o.samples(j, major, minor, sample_spacing, o.sample_phase)
            expected.append(max(0, hi - lo + 1))
    assert samples.tolist() == expected
    plan = segments.plan(s, orients, input_size, 1 << 40)
    table = plan.table()
    lines = layout.total_lines(orients)
    first, count = table[:lines, 0], table[:lines, 1]
    assert (count == -(-samples // plan.length)).all()
    assert (first == np.cumsum(count) - count).all()              # checkpoint items, line by line
    launched = table[lines:]
    assert len(launched) == plan.count == count.sum()
    # every (line, segment) exactly once, so every sample of every line exactly once
    pairs = set(map(tuple, launched.tolist()))
    assert pairs == {(j, k) for j in range(lines) for k in range(count[j])}
    covered = np.zeros(lines, np.int64)
    for j, k in launched:
        covered[j] += min(plan.length, samples[j] - k * plan.length)
    assert (covered == samples).all()
    # launch order: orientation by orientation, segment index outer, line inner
    orientation = np.searchsorted([o.first_line for o in orients], launched[:, 0], side="right")
    order = np.lexsort((launched[:, 0], launched[:, 1], orientation))
    assert (order == np.arange(len(order))).all()
    stored = plan.stored_checkpoints()
    assert stored.sum() == 2 * (plan.count - (count > 0).sum())   # all but a line's ends


def test_default_fills_a_large_gpu_at_1080p():
    s = lsao_gl.Settings()                                       # the defaults: K = 8 in 2x2 sets
    size = (1920, 1080)
    orients = layout.orientations(s.directions, s.line_spacing, s.sample_spacing, size, 0, s.interleave)
    plan = segments.plan(s, orients, size, 1 << 27)              # llvmpipe's storage block limit
    assert plan.count >= 150_000 and plan.segmented
    assert segments.checkpoint_bytes(plan.count, s.stack_capacity) <= 1 << 27
    whole = segments.plan(s.replace(segment_length=WHOLE_LINES), orients, size, 1 << 27)
    assert whole.count == layout.total_lines(orients) < 20_000 and not whole.segmented


def test_automatic_segments_follow_the_device(monkeypatch):
    """Whole lines where the lines already fill the device (a CPU renderer with a few cores),
    segments where a GPU's occupancy needs them."""
    s = lsao_gl.Settings()
    size = (1280 + 144, 720 + 144)
    orients = layout.orientations(s.directions, s.line_spacing, s.sample_spacing, size, 72, s.interleave)
    monkeypatch.setattr(segments.os, "cpu_count", lambda: 2)
    cpu = {"GL_RENDERER": "llvmpipe (LLVM 15.0.6, 256 bits)"}
    gpu = {"GL_RENDERER": "NVIDIA H100 80GB HBM3/PCIe/SSE2"}
    assert segments.is_software_renderer(cpu) and not segments.is_software_renderer(gpu)
    assert segments.target_invocations(cpu) == 2 * segments.CPU_INVOCATIONS_PER_CORE
    assert segments.target_invocations(gpu) == segments.TARGET_INVOCATIONS
    on_cpu = segments.plan(s, orients, size, 1 << 27, segments.target_invocations(cpu))
    on_gpu = segments.plan(s, orients, size, 1 << 27, segments.target_invocations(gpu))
    assert not on_cpu.segmented and on_cpu.count == layout.total_lines(orients)
    assert on_gpu.segmented and on_gpu.count > 10 * layout.total_lines(orients)
    # a frame whose samples per target invocation fall below a line's length is segmented there too
    tiny = (96, 96)
    few = layout.orientations(s.directions, s.line_spacing, s.sample_spacing, tiny, 0, s.interleave)
    small = segments.plan(s, few, tiny, 1 << 27, segments.target_invocations(cpu))
    assert small.segmented and small.count > segments.target_invocations(cpu)


def test_the_pass_sweeps_whole_lines_on_llvmpipe(ctx):
    if not segments.is_software_renderer(ctx.info):
        pytest.skip(f"the test context is not a CPU renderer: {ctx.info['GL_RENDERER']}")
    with lsao_gl.LSAOPass(ctx, (320, 180), guard_band=18) as p:
        assert not p.segments.segmented


def test_checkpoints_beyond_the_storage_limit():
    s = lsao_gl.Settings(segment_length=1, stack_capacity=16)     # the limit is sized for 16-entry stacks
    size, limit = (256, 256), 4 << 20
    orients = layout.orientations(s.directions, s.line_spacing, s.sample_spacing, size, 0, s.interleave)
    with pytest.raises(ValueError, match="segment_length 1 needs .* MiB of sweep checkpoints"):
        segments.plan(s, orients, size, limit)
    auto = segments.plan(s.replace(segment_length=0), orients, size, limit)   # lengthened to fit
    assert auto.segmented and auto.length > segments.min_segment_length(s)
    assert segments.checkpoint_bytes(auto.count, s.stack_capacity) <= limit
    shorter = segments.plan(s.replace(segment_length=auto.length - 1), orients, size, 1 << 40)
    assert segments.checkpoint_bytes(shorter.count, s.stack_capacity) > limit
    # with no room for any checkpoints it sweeps whole lines
    assert not segments.plan(s.replace(segment_length=0), orients, size, 1 << 10).segmented


def test_segment_length_is_validated():
    for bad in (-1, WHOLE_LINES + 1):
        with pytest.raises(ValueError, match="segment_length"):
            lsao_gl.Settings(segment_length=bad)
    with pytest.raises(TypeError, match="segment_length"):
        lsao_gl.Settings(segment_length=2.5)


# ---- what the pass launches --------------------------------------------------------------

def test_dispatches_at_1080p(ctx):
    size = (1920, 1080)
    depth = np.full((size[1], size[0]), 5.0, np.float32)       # a wall: cheap to sweep
    tex = ctx.texture(size, 1, depth.tobytes(), dtype="f4")
    projection = perspective(60, size[0] / size[1], 0.1, 100)
    try:
        with lsao_gl.LSAOPass(ctx, size) as ao:
            # the segments the automatic length makes on a large GPU (on llvmpipe it sweeps whole lines)
            on_gpu = segments.plan(ao.settings, ao.orientations, ao.input_size, 1 << 27)
            ao.update(segment_length=on_gpu.length)
            ao.run(tex, projection, linear_depth=True)
            assert ao.dispatches["sweep"] >= 150_000
            assert ao.dispatches["sweep_state"] >= 2 * ao.total_lines
            depths = ao.checkpoint_depths()
            assert len(depths) and depths.min() >= 1 and depths.max() <= 2   # a plane is one piece
            ao.update(segment_length=WHOLE_LINES)
            ao.run(tex, projection, linear_depth=True)
            assert "sweep_state" not in ao.dispatches
            assert ao.dispatches["sweep"] == (ao.total_lines + 63) // 64 * 64
            assert ao.checkpoint_depths() is None
            assert ao.read().min() >= 0.99
    finally:
        tex.release()


# ---- segmented == whole lines ------------------------------------------------------------

MODES = [dict(), dict(stack_capacity=2), dict(stack_capacity=3, estimator="horizon"),
         dict(estimator="paper", occluders="largest"), dict(estimator="paper", occluders="largest", stack_capacity=3),
         dict(estimator="cosine", occluders="largest", stack_capacity=4), dict(falloff="quadratic", radius=0.3),
         dict(dense_occluders=False)]


@pytest.mark.parametrize("settings", MODES, ids=[str(m) for m in MODES])
@pytest.mark.parametrize("length", [1, 3, 17])
def test_segments_equal_whole_lines_on_the_demo(ctx, demo_frame, settings, length):
    a, b = _segmented_and_whole(ctx, demo_frame, length, **settings)
    assert np.abs(a - b).max() <= TOLERANCE
    assert b.min() < 0.9       # something is occluded: the stacks matter


def test_segments_equal_whole_lines_with_normals_guard_and_spacing(ctx, demo_frame):
    a, b = _segmented_and_whole(ctx, demo_frame, 2, use_normals=True, sample_spacing=2, line_spacing=1.5)
    assert np.abs(a - b).max() <= TOLERANCE
    size, g = (64, 48), 6
    cam = analytic.default_camera(size)
    wide = analytic.Camera(cam.view, with_guard_band(cam.projection, size, g))
    frame = analytic.demo_scene().render(wide, (size[0] + 2 * g, size[1] + 2 * g))
    a, b = _segmented_and_whole(ctx, frame, 4, guard_band=g)
    assert a.shape == (size[1], size[0]) and np.abs(a - b).max() <= TOLERANCE
    cam = analytic.Camera(analytic.look_at((0, 2.0, 3.0), (0, 0.5, -2.0)), orthographic(2.5, 64 / 48, 0.1, 20))
    frame = analytic.demo_scene().render(cam, size)
    a, b = _segmented_and_whole(ctx, frame, 5, use_normals=True)
    assert np.abs(a - b).max() <= TOLERANCE


@pytest.mark.parametrize("tilt", [0, 60, 85])
def test_segments_keep_planes_unoccluded(ctx, tilt):
    frame = analytic.plane_frame((96, 96), tilt, fov=min(60.0, 1.6 * (90 - tilt)))
    for occluders in ("stack", "largest"):
        a, b = _segmented_and_whole(ctx, frame, 7, use_normals=True, occluders=occluders)
        assert np.abs(a - b).max() <= TOLERANCE and a.min() >= 0.99


def test_segments_equal_whole_lines_at_the_crease(ctx):
    case = analytic.crease_case()
    for settings in (dict(), dict(estimator="paper", occluders="largest")):
        a, b = _segmented_and_whole(ctx, case.frame, 9, radius=0.5, **settings)
        assert np.abs(a - b).max() <= TOLERANCE
        assert a[case.floor].min() < 0.8


def test_segments_equal_whole_lines_on_the_report_scenes(ctx):
    pytest.importorskip("trimesh")
    from lsao_gl.bench.report_scenes import report_scenes
    from lsao_gl.render.gbuffer import GBuffer, SceneBuffers

    size, g = (160, 96), 8
    for name, scene, camera in report_scenes():
        gb, buffers = GBuffer(ctx, size, g), SceneBuffers(ctx, scene)
        try:
            gb.render(buffers, camera.view(), camera.projection(size[0] / size[1]), albedo=False)
            results = {}
            for length in (0, 5, WHOLE_LINES):
                with lsao_gl.LSAOPass(ctx, size, guard_band=g, radius=scene.default_radius,
                                      segment_length=length) as ao:
                    ao.run(gb.view_depth, gb.projection(camera.projection(size[0] / size[1])), gb.normals,
                           linear_depth=True)
                    results[length] = ao.read()
        finally:
            buffers.release()
            gb.release()
        whole = results[WHOLE_LINES]
        assert whole.min() < 0.9, name
        for length in (0, 5):
            assert np.abs(results[length] - whole).max() <= TOLERANCE, (name, length)


def test_update_resizes_the_checkpoints(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    tex = ctx.texture((w, h), 1, demo_frame.depth.tobytes(), dtype="f4")
    try:
        with lsao_gl.LSAOPass(ctx, (w, h), segment_length=5) as ao:
            ao.run(tex, demo_frame.projection, linear_depth=False)
            ao.update(stack_capacity=40)     # a larger stack per checkpoint
            ao.run(tex, demo_frame.projection, linear_depth=False)
            updated = ao.read()
            assert ao.segments.length == 5
        fresh = _visibility(ctx, demo_frame, stack_capacity=40, segment_length=WHOLE_LINES)
        assert np.abs(updated - fresh).max() <= TOLERANCE
    finally:
        tex.release()
