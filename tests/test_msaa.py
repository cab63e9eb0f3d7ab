"""A multisampled depth input is resolved inside the pass to the nearest of each pixel's samples:
away from silhouettes the result matches the pass on the single-sampled render of the same scene."""
import moderngl
import numpy as np
import pytest

import lsao_gl
from lsao_gl import glstate
from lsao_gl.constants import TEXTURE_UNITS
from lsao_gl.projection import Projection

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")

SIZE = (128, 96)
_VERTEX = """#version 430
uniform mat4 u_mvp; uniform mat4 u_view; in vec3 in_position; centroid out float v_depth;
void main() { v_depth = -(u_view * vec4(in_position, 1.0)).z; gl_Position = u_mvp * vec4(in_position, 1.0); }"""
_FRAGMENT = """#version 430
centroid in float v_depth; out float out_depth; void main() { out_depth = v_depth; }"""


def _courtyard_view():
    from lsao_gl.render import Camera, courtyard
    scene = courtyard()
    camera = Camera.for_scene(scene, SIZE[0] / SIZE[1], pitch=40.0)
    camera.zoom(0.45)              # inside the walls: the floor, the arches and their contacts fill the view
    return scene, camera.view(), camera.projection(SIZE[0] / SIZE[1])


def _render(ctx, samples: int, shift=(0.0, 0.0)):
    """The courtyard's window depth (a depth texture) and linear view depth (R32F), both with
    ``samples`` samples per pixel (0: single-sampled), the image moved by ``shift`` pixels."""
    scene, view, projection = _courtyard_view()
    program = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
    moved = np.eye(4)
    moved[:2, 3] = 2.0 * np.asarray(shift) / SIZE
    program["u_mvp"].write(np.asarray(moved @ projection @ view, "f4").T.tobytes())
    program["u_view"].write(np.asarray(view, "f4").T.tobytes())
    vbo = ctx.buffer(np.ascontiguousarray(scene.positions, "f4").tobytes())
    vao = ctx.vertex_array(program, [(vbo, "3f", "in_position")])
    depth = ctx.depth_texture(SIZE, samples=samples)
    linear = ctx.texture(SIZE, 1, dtype="f4", samples=samples)
    fbo = ctx.framebuffer([linear], depth)
    with glstate.kept_framebuffer(ctx):
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        vao.render(moderngl.TRIANGLES)
        ctx.disable(moderngl.DEPTH_TEST)
    for obj in (fbo, vao, vbo, program):
        obj.release()
    return depth, linear, projection


def _interior(depth_single, projection, reach: int = 2, step: float = 0.05):
    """Pixels more than ``reach`` pixels from any silhouette or sky: no two adjacent pixels in
    their (2 reach + 1)^2 neighbourhood differ in view depth by more than ``step`` (relative)."""
    z = -Projection(projection).view_z(depth_single)
    z = np.where(np.isfinite(z) & (depth_single < 1.0), z, np.inf)
    edge = np.zeros(z.shape, bool)
    with np.errstate(invalid="ignore"):
        jump_x = ~(np.abs(z[:, 1:] / z[:, :-1] - 1.0) <= step)
        jump_y = ~(np.abs(z[1:] / z[:-1] - 1.0) <= step)
    edge[:, 1:] |= jump_x
    edge[:, :-1] |= jump_x
    edge[1:] |= jump_y
    edge[:-1] |= jump_y
    edge |= ~np.isfinite(z)
    pad = np.pad(edge, reach, mode="edge")
    h, w = z.shape
    return ~np.any([pad[dy:dy + h, dx:dx + w] for dy in range(2 * reach + 1) for dx in range(2 * reach + 1)], axis=0)


def _depth_array(texture):
    return np.frombuffer(texture.read(), np.float32).reshape(SIZE[1], SIZE[0])


@pytest.mark.parametrize("interleave", [1, 2])
def test_msaa_depth_matches_the_single_sampled_render_away_from_edges(ctx, interleave):
    _, _, projection = _courtyard_view()
    radius = 0.06 * 12.0
    single, single_linear, _ = _render(ctx, 0)
    multi, multi_linear, _ = _render(ctx, 4)
    shifted, shifted_linear, _ = _render(ctx, 0, shift=(0.375, 0.125))   # a sample of the 4x pattern
    try:
        with lsao_gl.LSAOPass(ctx, SIZE, radius=radius, interleave=interleave) as ao:
            ao.run(single, projection)
            reference = ao.read()
            ao.run(multi, projection)
            from_multi = ao.read()
            ao.run(multi_linear, projection, linear_depth=True)
            from_multi_linear = ao.read()
            ao.run(shifted, projection)
            from_shifted = ao.read()
        interior = _interior(_depth_array(single), projection)
        assert interior.mean() > 0.4 and reference[interior].min() < 0.7     # most pixels, and occluded ones
        # The nearest sample lies 0.4 px off the pixel centre, so surfaces move by a fraction of
        # a pixel (silhouettes, and the sweep's lines past them, most): the yardstick is what
        # moving the single-sampled image by one sample's offset of the 4x pattern changes.
        # Measured at 128x96 on llvmpipe, |V error| mean / 99th percentile, interleave 1 and 2:
        # window depth 0.0062 / 0.099 and 0.0063 / 0.095, linear depth (per-pixel values in a
        # multisampled R32F) 0.0095 / 0.134 and 0.0095 / 0.139; the shifted image 0.0092 / 0.152
        # and 0.0078 / 0.120.
        shift = np.abs(from_shifted - reference)[interior]
        for resolved in (from_multi, from_multi_linear):
            error = np.abs(resolved - reference)[interior]
            assert error.mean() < 1.5 * shift.mean() and error.mean() < 0.015, (error.mean(), shift.mean())
            assert np.quantile(error, 0.99) < 1.5 * np.quantile(shift, 0.99)
        sky = _depth_array(single) == 1.0
        assert sky.any() and (from_multi[interior_of_sky(sky)] == 1.0).all()
    finally:
        for tex in (single, single_linear, multi, multi_linear, shifted, shifted_linear):
            tex.release()


def interior_of_sky(sky, reach: int = 2):
    """Sky pixels whose whole (2 reach + 1)^2 neighbourhood is sky."""
    pad = np.pad(sky, reach, mode="edge")
    h, w = sky.shape
    return np.all([pad[dy:dy + h, dx:dx + w] for dy in range(2 * reach + 1) for dx in range(2 * reach + 1)], axis=0)


def test_msaa_keeps_the_app_multisample_binding(ctx):
    if glstate.gl_library() is None:
        pytest.skip("no GL library to query state with")
    multi, multi_linear, projection = _render(ctx, 4)
    app_texture = ctx.texture((4, 4), 4, samples=4)
    with lsao_gl.LSAOPass(ctx, SIZE) as ao:
        app_texture.use(TEXTURE_UNITS["INPUT"])      # the app's own multisampled texture on the unit the pass reads
        before = glstate.snapshot()
        ao.run(multi, projection)
        assert glstate.snapshot()["units"] == before["units"]
    assert before["units"][TEXTURE_UNITS["INPUT"]][2] == app_texture.glo
    for tex in (app_texture, multi, multi_linear):
        tex.release()


def test_multisampled_colour_is_refused_in_one_line(ctx):
    rgba = ctx.texture(SIZE, 4, dtype="f4", samples=4)
    with lsao_gl.LSAOPass(ctx, SIZE) as ao:
        with pytest.raises(ValueError, match="1-channel float"):
            ao.run(rgba, lsao_gl.perspective(60, 4 / 3, 0.1, 100))
    rgba.release()
