"""Accumulation of a still view: the mean of frames run with turning direction sets, exact, and
converging (what the viewer shows while the camera is still)."""
import numpy as np
import pytest

import lsao_gl
from lsao_gl import glstate


def _depth_texture(ctx, frame):
    h, w = frame.depth.shape
    return ctx.texture((w, h), 1, frame.depth.astype(np.float32).tobytes(), dtype="f4")


def test_the_mean_is_the_mean_of_the_frames(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth = _depth_texture(ctx, demo_frame)
    frames = []
    with lsao_gl.LSAOPass(ctx, (w, h)) as ao, lsao_gl.Accumulation(ctx, (w, h)) as acc:
        ao.run(depth, demo_frame.projection, linear_depth=False)
        static = ao.read()
        for n in range(6):
            mean = acc.add(ao.run(depth, demo_frame.projection, linear_depth=False, frame=n))
            frames.append(ao.read().astype(np.float64))
            got = np.frombuffer(mean.read(), np.float32).reshape(h, w)
            assert np.abs(got - np.mean(frames, axis=0)).max() < 2e-6
        assert acc.count == 6
        acc.reset()
        acc.add(ao.run(depth, demo_frame.projection, linear_depth=False, frame=0))
        assert np.array_equal(np.frombuffer(acc.mean.read(), np.float32).reshape(h, w), frames[0])
    depth.release()
    assert np.array_equal(frames[0], static)                  # frame 0 is the static mode's directions
    assert all(np.abs(f - frames[0]).max() > 1e-3 for f in frames[1:])    # the sets turn per frame


def test_accumulating_converges_on_a_grazing_view(ctx):
    from lsao_gl.render import Camera, courtyard
    from lsao_gl.render.renderer import Renderer
    scene = courtyard()
    size = (128, 72)
    camera = Camera.for_scene(scene, size[0] / size[1], pitch=3.0)
    camera.zoom(0.6)
    means = {}
    renderer = Renderer(ctx, scene, size, radius=scene.default_radius, guard_band=8)
    try:
        for n in range(32):
            renderer.render(camera, "ao", frame=n)
            if n + 1 in (1, 2, 4, 8, 32):
                means[n + 1] = np.frombuffer(renderer.accumulation.mean.read(), np.float32).reshape(72, 128).copy()
        shown = renderer.read()[..., 0]
    finally:
        renderer.release()
    assert np.array_equal(shown, means[32])                    # the composite shows the mean
    gap = {n: float(np.abs(means[n] - means[32]).mean()) for n in (1, 2, 4, 8)}
    # the frames' angular noise averages out (measured at 128x72 on llvmpipe, mean |V_n - V_32|
    # for n = 1, 2, 4, 8: 0.0038, 0.0027, 0.0019, 0.0012)
    assert gap[1] > gap[2] > gap[4] > gap[8] and gap[8] < 0.5 * gap[1], gap


def test_bad_input_is_one_clear_error_and_the_state_is_kept(ctx):
    with lsao_gl.Accumulation(ctx, (16, 8)) as acc:
        wrong = ctx.texture((8, 8), 1, dtype="f4")
        with pytest.raises(ValueError, match="r32f texture of 16x8"):
            acc.add(wrong)
        right = ctx.texture((16, 8), 1, np.full(128, 0.5, np.float32).tobytes(), dtype="f4")
        if glstate.gl_library() is not None:
            app = ctx.compute_shader("#version 430\nlayout(local_size_x = 1) in;\nvoid main() {}")
            app.run(1)                               # the app's program is bound
            before = glstate.snapshot()
            acc.add(right)
            assert glstate.snapshot() == before and before["program"] == app.glo
            app.release()
        wrong.release()
        right.release()
