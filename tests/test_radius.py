"""suggest_radius: 6 % of the visible surface's view-space box, from depth and projection alone."""
import math

import numpy as np
import pytest

import lsao_gl
from lsao_gl.testing import analytic


def test_a_facing_plane_gets_six_percent_of_its_central_box():
    # A plane facing the camera at distance 5 fills the 60-degree view: its visible part spans
    # 2 * 5 tan 30 on both axes; the central 90 % of it, diagonally, times 6 %.
    frame = analytic.plane_frame((96, 96), 0.0, distance=5.0, fov=60.0)
    expected = 0.06 * math.sqrt(2.0) * 0.9 * 2.0 * 5.0 * math.tan(math.radians(30.0))
    assert lsao_gl.suggest_radius(frame.depth, frame.projection) == pytest.approx(expected, rel=0.02)


def test_the_radius_follows_the_scene_scale_and_the_input_kind(ctx):
    frame = analytic.demo_scene().render(analytic.default_camera((80, 60)), (80, 60))
    window = lsao_gl.suggest_radius(frame.depth, frame.projection)
    linear = -lsao_gl.Projection(frame.projection).view_z(frame.depth)
    assert lsao_gl.suggest_radius(linear, frame.projection, linear_depth=True) == pytest.approx(window, rel=1e-6)
    bigger = lsao_gl.suggest_radius(np.nan_to_num(10.0 * linear), frame.projection, linear_depth=True)
    assert bigger == pytest.approx(10.0 * window, rel=1e-6)              # view units: it scales with the scene
    texture = ctx.texture((80, 60), 1, frame.depth.astype(np.float32).tobytes(), dtype="f4")
    assert lsao_gl.suggest_radius(texture, frame.projection) == pytest.approx(window, rel=1e-6)
    texture.release()


def test_on_the_courtyard_it_is_near_the_scene_box_rule():
    from lsao_gl.render import Camera, courtyard
    scene = courtyard()
    camera = Camera.for_scene(scene, 4 / 3)
    size = (96, 72)
    from lsao_gl.render.renderer import Renderer
    ctx = lsao_gl.default_context()
    with_box = scene.default_radius
    renderer = Renderer(ctx, scene, size, radius=with_box)
    try:
        renderer.render(camera, "depth")
        depth = np.frombuffer(renderer.gbuffer.depth.read(), np.float32).reshape(size[1], size[0])
        from_view = lsao_gl.suggest_radius(depth, camera.projection(size[0] / size[1]))
    finally:
        renderer.release()
    # measured: 1.08 times the scene-box rule on this framing (0.83 zoomed in to 0.45 at pitch 40)
    assert 0.7 < from_view / with_box < 1.4, (from_view, with_box)


def test_all_sky_is_one_clear_error():
    with pytest.raises(ValueError, match="no surface"):
        lsao_gl.suggest_radius(np.ones((8, 8)), lsao_gl.perspective(60, 1, 0.1, 10))
