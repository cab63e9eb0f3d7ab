"""State hygiene: after a pass runs, the app's GL bindings are as they were."""
import ctypes

import moderngl
import pytest

import lsao_gl
from lsao_gl import glstate
from lsao_gl.bench.baselines import HBAOPass
from lsao_gl.bench.peers import HBAOPlusPass, XeGTAOPass


def raw_state(ctx):
    gl = glstate.gl_library()
    v = (ctypes.c_int * 4)()
    gl.glGetIntegerv(0x0BA2, v)
    fbo = ctypes.c_int()
    gl.glGetIntegerv(0x8CA6, ctypes.byref(fbo))   # GL_DRAW_FRAMEBUFFER_BINDING
    return {"bindings": glstate.snapshot(texture_units=range(6), image_units=range(8), storage_bindings=range(9),
                                         uniform_blocks=range(3)),
            "viewport": list(v), "framebuffer": fbo.value}


@pytest.mark.parametrize("make", [lambda ctx, s: lsao_gl.LSAOPass(ctx, s), lambda ctx, s: HBAOPass(ctx, s),
                                  lambda ctx, s: XeGTAOPass(ctx, s), lambda ctx, s: HBAOPlusPass(ctx, s)],
                         ids=["lsao", "hbao", "xegtao", "hbao+"])
def test_app_state_is_untouched(ctx, demo_frame, make):
    if glstate.gl_library() is None:
        pytest.skip("no GL library to query state with")
    h, w = demo_frame.depth.shape
    depth = ctx.texture((w, h), 1, demo_frame.depth.tobytes(), dtype="f4")
    normals = ctx.texture((w, h), 3, demo_frame.normals.tobytes(), dtype="f4")
    # The app's state: its program bound (after a draw), textures on units 0..3, an image,
    # storage buffers, uniform buffers, its framebuffer and a viewport of its own.
    colour = ctx.texture((w, h), 4)
    fbo = ctx.framebuffer([colour])
    prog = ctx.program(vertex_shader="#version 430\nvoid main() { gl_Position = vec4(0.0); }",
                       fragment_shader="#version 430\nout vec4 c; void main() { c = vec4(1.0); }")
    vao = ctx.vertex_array(prog, [])
    fbo.use()
    vao.render(moderngl.POINTS, vertices=1)
    app_textures = [ctx.texture((4, 4), 4) for _ in range(4)]
    for unit, tex in enumerate(app_textures):
        tex.use(unit)
    app_image = ctx.texture((4, 4), 1, dtype="f4")
    app_image.bind_to_image(1, read=True, write=False)
    app_buffers = [ctx.buffer(reserve=64) for _ in range(5)]
    for i, buf in enumerate(app_buffers):
        buf.bind_to_storage_buffer(i)
    app_blocks = [ctx.buffer(reserve=256) for _ in range(2)]
    for i, buf in enumerate(app_blocks):
        buf.bind_to_uniform_block(i)
    ctx.viewport = (3, 4, 20, 10)
    before = raw_state(ctx)
    with make(ctx, (w, h)) as p:
        p.run(depth, demo_frame.projection, normals, linear_depth=False)
        after = raw_state(ctx)
    assert after == before
    assert before["bindings"]["program"] == prog.glo
    ctx.detect_framebuffer(0).use()   # never release a bound framebuffer (moderngl would rebind it)
    assert before["bindings"]["blocks"][1][0] == app_blocks[1].glo
    for obj in [depth, normals, colour, fbo, prog, vao, app_image, *app_textures, *app_buffers, *app_blocks]:
        obj.release()


ARRAY_BUFFER, ARRAY_BUFFER_BINDING = 0x8892, 0x8894


def _moderngl_state(ctx):
    """What moderngl itself changes when it creates, writes or reads an object: the active unit,
    the textures on its default unit (the last) and the GL_ARRAY_BUFFER binding."""
    gl = glstate.gl_library()
    active = glstate._get(gl, glstate.ACTIVE_TEXTURE)
    gl.glActiveTexture(glstate.TEXTURE0 + ctx.default_texture_unit)
    on_default = (glstate._get(gl, glstate.TEXTURE_BINDING_2D), glstate._get(gl, glstate.TEXTURE_BINDING_2D_MULTISAMPLE))
    gl.glActiveTexture(active)
    return {"active": active - glstate.TEXTURE0, "default unit": on_default,
            "array buffer": glstate._get(gl, ARRAY_BUFFER_BINDING)}


def test_active_unit_and_array_buffer_are_kept_through_the_pass_lifetime(ctx, demo_frame):
    # The pass used to leave GL_ACTIVE_TEXTURE on unit 31 when built (a raw-GL app's next bind
    # went there) and GL_ARRAY_BUFFER_BINDING changed on construct, run, update and resize (0
    # after release).
    if glstate.gl_library() is None:
        pytest.skip("no GL library to query state with")
    gl = glstate.gl_library()
    h, w = demo_frame.depth.shape
    depth = ctx.texture((w, h), 1, demo_frame.depth.tobytes(), dtype="f4")
    app_buffer = ctx.buffer(reserve=64)
    app_textures = [ctx.texture((4, 4), 4), ctx.texture((4, 4), 4)]

    def app_binds():
        gl.glActiveTexture(glstate.TEXTURE0 + ctx.default_texture_unit)
        gl.glBindTexture(glstate.TEXTURE_2D, app_textures[1].glo)   # the app's own use of the last unit
        gl.glActiveTexture(glstate.TEXTURE0 + 2)
        gl.glBindTexture(glstate.TEXTURE_2D, app_textures[0].glo)
        gl.glBindBuffer(ARRAY_BUFFER, app_buffer.glo)

    app_binds()
    before = _moderngl_state(ctx)
    assert before == {"active": 2, "default unit": (app_textures[1].glo, 0), "array buffer": app_buffer.glo}
    p = lsao_gl.LSAOPass(ctx, (w, h))
    steps = [("construct", lambda: None),
             ("run", lambda: p.run(depth, demo_frame.projection, linear_depth=False)),
             ("run with a frame", lambda: p.run(depth, demo_frame.projection, linear_depth=False, frame=5)),
             ("read", p.read),
             ("update a block setting", lambda: p.update(radius=0.7)),
             ("update a layout setting", lambda: p.update(directions=12)),
             ("run", lambda: p.run(depth, demo_frame.projection, linear_depth=False)),
             ("resize", lambda: p.resize((w - 4, h - 2))),
             ("release", p.release)]
    for name, step in steps:
        step()
        assert _moderngl_state(ctx) == before, name
        app_binds()
    for obj in [depth, app_buffer, *app_textures]:
        obj.release()
