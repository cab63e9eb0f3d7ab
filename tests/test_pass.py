"""Sky, non-finite input, sizes, settings ranges, determinism, input kinds, lifetimes."""

import moderngl
import numpy as np
import pytest

import lsao_gl
from lsao_gl.testing import analytic, numpy_twin
from lsao_gl.projection import perspective

PROJ = perspective(60, 1.0, 0.1, 100)


def test_sky_is_one_and_does_not_darken(ctx, demo_frame):
    v = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=ctx)
    assert (v[demo_frame.object_id < 0] == 1.0).all()
    # A plane next to a sky region: same as a plane alone.
    frame = analytic.plane_frame((64, 64), 0)
    depth = frame.depth.copy()
    depth[:, 40:] = 1.0
    a = lsao_gl.ambient_obscurance(frame.depth, frame.projection, ctx=ctx)
    b = lsao_gl.ambient_obscurance(depth, frame.projection, ctx=ctx)
    assert (b[:, 40:] == 1.0).all()
    assert np.abs(a[:, :40] - b[:, :40]).max() < 1e-3


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_depth_is_sky(ctx, demo_frame, bad):
    depth = demo_frame.depth.copy()
    depth[10:20, 10:30] = bad
    depth[::7, ::5] = bad
    v = lsao_gl.ambient_obscurance(depth, demo_frame.projection, ctx=ctx)
    assert np.isfinite(v).all() and v.min() >= 0 and v.max() <= 1
    assert (v[10:20, 10:30] == 1.0).all()


@pytest.mark.parametrize("bad", [-0.5, 1.5])
def test_window_depth_out_of_range_is_an_error(ctx, demo_frame, bad):
    depth = demo_frame.depth.copy()
    depth[10:20, 10:30] = bad
    with pytest.raises(ValueError, match=r"outside window depth's \[0, 1\]: pass linear_depth=True"):
        lsao_gl.ambient_obscurance(depth, demo_frame.projection, ctx=ctx)


def test_linear_depth_without_its_flag_names_the_flag(ctx, demo_frame):
    # Linear view depth taken as window depth used to be all sky (V = 1) without a word.
    linear = numpy_twin.linearize(demo_frame.depth, demo_frame.projection)
    linear = np.where(np.isfinite(linear), -linear, np.inf).astype(np.float32)   # distance along -z
    with pytest.raises(ValueError, match="pass linear_depth=True") as info:
        lsao_gl.ambient_obscurance(linear, demo_frame.projection, ctx=ctx)
    assert "\n" not in str(info.value)
    v = lsao_gl.ambient_obscurance(linear, demo_frame.projection, linear_depth=True, ctx=ctx)
    window = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=ctx)
    assert v.min() < 0.9 and np.abs(v - window).mean() < 2e-3
    # The same through LSAOPass.run: a float texture said to hold window depth is read once.
    h, w = linear.shape
    tex = ctx.texture((w, h), 1, linear.tobytes(), dtype="f4")
    good = ctx.texture((w, h), 1, demo_frame.depth.astype(np.float32).tobytes(), dtype="f4")
    try:
        with lsao_gl.LSAOPass(ctx, (w, h)) as ao:
            with pytest.raises(ValueError, match="pass linear_depth=True"):
                ao.run(tex, demo_frame.projection, linear_depth=False)
            ao.run(tex, demo_frame.projection)                    # a float texture's default: linear
            assert np.abs(ao.read() - window).mean() < 2e-3
        with lsao_gl.LSAOPass(ctx, (w, h)) as ao:
            ao.run(good, demo_frame.projection, linear_depth=False)
            assert np.abs(ao.read() - window).max() < 1e-5
    finally:
        tex.release()
        good.release()


def test_ambient_obscurance_from_worker_threads(demo_frame):
    # Worker threads used to fail with "cannot create buffer": the one shared headless context
    # was current in another thread. Threads now borrow contexts from a pool: never one context in
    # two threads at once, and a thread's context goes back to the pool (alive) when it ends.
    import gc
    import threading
    from concurrent.futures import ThreadPoolExecutor
    from lsao_gl import glstate
    from lsao_gl.functional import CONTEXTS
    expected = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection)
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda _: lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection),
                                range(4)))
    assert all(r.tobytes() == expected.tobytes() for r in results)
    together = threading.Barrier(2)

    def hold(_):
        ctx = lsao_gl.default_context()
        together.wait(timeout=30)       # both threads hold theirs at the same time
        return ctx

    with ThreadPoolExecutor(max_workers=2) as pool:
        contexts = list(pool.map(hold, range(2)))
    assert contexts[0] is not contexts[1]
    gc.collect()
    idle = [entry.ctx for entry in CONTEXTS._idle]
    assert all(glstate.alive(c) and any(c is i for i in idle) for c in contexts)   # given back with their threads


@pytest.mark.parametrize("size", [(1, 1), (1, 17), (17, 1), (2, 3), (13, 7), (31, 29), (97, 5)])
def test_odd_sizes(ctx, size):
    frame = analytic.demo_scene().render(analytic.default_camera(size), size)
    full = lsao_gl.Settings(resolution=1.0, dense_occluders=True)
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, ctx=ctx, settings=full)
    assert v.shape == (size[1], size[0])
    assert np.isfinite(v).all() and v.min() >= 0 and v.max() <= 1
    ref = numpy_twin.reference_obscurance(numpy_twin.linearize(frame.depth, frame.projection), frame.projection, full)
    assert np.abs(v - ref).max() < 1e-4
    for resolution in (0.5, 0.25):      # the reduced pass at these sizes (its stages: tests/test_reduced.py)
        v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, ctx=ctx, resolution=resolution)
        assert v.shape == (size[1], size[0])
        assert np.isfinite(v).all() and v.min() >= 0 and v.max() <= 1


@pytest.mark.parametrize("k", [2, 4, 6, 8, 12, 16, 24, 32, 48, 64])
def test_direction_counts(ctx, demo_frame, k):
    v = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, directions=k, ctx=ctx)
    assert np.isfinite(v).all() and 0.0 <= v.min() < 0.95 and v.max() <= 1.0


def test_tiny_radius_is_unoccluded(ctx, demo_frame):
    v = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, radius=1e-4, ctx=ctx)
    assert v.min() > 0.99


def test_two_runs_identical_bits(ctx, demo_frame):
    a = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, normals=demo_frame.normals, ctx=ctx)
    b = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, normals=demo_frame.normals, ctx=ctx)
    assert a.tobytes() == b.tobytes()


def test_linear_depth_equals_window_depth(ctx, demo_frame):
    a = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=ctx)
    linear = np.where(np.isnan(demo_frame.view_z), np.inf, -demo_frame.view_z).astype(np.float32)
    b = lsao_gl.ambient_obscurance(linear, demo_frame.projection, linear_depth=True, ctx=ctx)
    # window depth in float32 loses a little precision against the exact linear depth
    assert np.abs(a - b).mean() < 1e-3


def _render_depth_texture(ctx, frame):
    """Draw a full-screen triangle writing the frame's depth into a DEPTH_COMPONENT24
    texture, as an app's G-buffer would hold it."""
    h, w = frame.depth.shape
    src = ctx.texture((w, h), 1, frame.depth.tobytes(), dtype="f4")
    depth = ctx.depth_texture((w, h))
    fbo = ctx.framebuffer(depth_attachment=depth)
    prog = ctx.program(vertex_shader="""#version 430
        void main() { vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2); gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0); }""",
                       fragment_shader="""#version 430
        uniform sampler2D src; void main() { gl_FragDepth = texelFetch(src, ivec2(gl_FragCoord.xy), 0).r; }""")
    vao = ctx.vertex_array(prog, [])
    fbo.use()
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "1"   # always
    src.use(0)
    vao.render(moderngl.TRIANGLES, vertices=3)
    ctx.depth_func = "<"
    ctx.disable(moderngl.DEPTH_TEST)
    ctx.detect_framebuffer(0).use()   # never release a bound framebuffer (moderngl would rebind it)
    for obj in (vao, prog, fbo, src):
        obj.release()
    return depth


def test_depth24_texture_input(ctx, demo_frame):
    depth = _render_depth_texture(ctx, demo_frame)
    h, w = demo_frame.depth.shape
    stored = np.frombuffer(depth.read(), dtype=np.float32).reshape(h, w)
    with lsao_gl.LSAOPass(ctx, (w, h)) as ao:
        ao.run(depth, demo_frame.projection)
        v = ao.read()
    expect = lsao_gl.ambient_obscurance(stored, demo_frame.projection, ctx=ctx)
    assert np.abs(v - expect).max() < 1e-5
    assert depth.compare_func != ""   # the app's texture state is untouched
    depth.release()


def test_pyrr_projection(ctx, demo_frame):
    import pyrr
    h, w = demo_frame.depth.shape
    proj = pyrr.matrix44.create_perspective_projection(60.0, w / h, 0.1, 100.0, dtype="f4")
    ours = perspective(60.0, w / h, 0.1, 100.0)
    assert np.allclose(lsao_gl.Projection(proj).matrix, ours, atol=1e-6)
    assert np.allclose(lsao_gl.Projection(pyrr.Matrix44(proj)).matrix, ours, atol=1e-6)
    ortho = pyrr.matrix44.create_orthogonal_projection(-2, 3, -1, 1.5, 0.1, 50.0)
    p = lsao_gl.Projection(ortho)
    assert not p.perspective and np.isclose(p.matrix[0, 3], -(3 - 2) / 5)


def test_pass_lifetime(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth = ctx.texture((w, h), 1, demo_frame.depth.tobytes(), dtype="f4")
    ao = lsao_gl.LSAOPass(ctx, (w, h))
    out = ao.run(depth, demo_frame.projection, linear_depth=False)
    assert out is ao.visibility and out.size == (w, h) and out.components == 1 and out.dtype == "f4"
    ao.update(directions=8, radius=0.3)
    ao.run(depth, demo_frame.projection, linear_depth=False)
    ao.resize((w, h))
    ao.release()
    ao.release()   # idempotent
    with pytest.raises(RuntimeError):
        ao.run(depth, demo_frame.projection)
    assert len(depth.read()) == w * h * 4   # the app's texture is alive
    depth.release()


def test_presets_run_and_are_ordered_by_work(ctx):
    # Each preset runs; higher presets do more of the sweep's counted work: line samples, and
    # the polyline vertices their receivers walk (the stack's capacity bounds them). Their
    # measured prices are in docs/benchmark.md and docs/accuracy.md, not asserted here.
    frame = analytic.demo_scene().render(analytic.default_camera((128, 96)), (128, 96))
    depth = ctx.texture((128, 96), 1, frame.depth.tobytes(), dtype="f4")
    order = ("fast", "low", "medium", "high", "ultra")
    work = {}
    try:
        for name in order:
            with lsao_gl.LSAOPass(ctx, (128, 96), settings=lsao_gl.Settings.preset(name)) as ao:
                ao.count_work = True
                ao.run(depth, frame.projection, linear_depth=False)
                v = ao.read()
                counts = ao.work_counts()["sweep"]
            assert np.isfinite(v).all() and v.min() < 0.95
            work[name] = (counts["samples"], counts["vertices_walked"])
    finally:
        depth.release()
    for lower, higher in zip(order, order[1:]):
        assert all(a <= b for a, b in zip(work[lower], work[higher])) and work[lower] != work[higher], work
    assert lsao_gl.Settings.preset("medium") == lsao_gl.Settings()
    assert lsao_gl.Settings.preset("low", radius=2.0).radius == 2.0
    with pytest.raises(ValueError, match="unknown preset"):
        lsao_gl.Settings.preset("extreme")
