"""Every bad input gets a clear ValueError/TypeError before any GL call."""
import moderngl
import numpy as np
import pytest

import lsao_gl
from lsao_gl.projection import perspective

PROJ = perspective(60, 1.0, 0.1, 100)
DEPTH = np.full((16, 16), 0.5, np.float32)


@pytest.mark.parametrize("settings, error, words", [
    (dict(directions=7), ValueError, "even"),
    (dict(directions=0), ValueError, "directions"),
    (dict(directions=66), ValueError, "directions"),
    (dict(directions=16.0), TypeError, "integer"),
    (dict(radius=0.0), ValueError, "radius"),
    (dict(radius=-1.0), ValueError, "radius"),
    (dict(radius=float("nan")), ValueError, "radius"),
    (dict(radius=float("inf")), ValueError, "radius"),
    (dict(radius="big"), TypeError, "radius"),
    (dict(falloff="gaussian"), ValueError, "falloff"),
    (dict(line_spacing=0.5), ValueError, "line_spacing"),
    (dict(sample_spacing=0), ValueError, "sample_spacing"),
    (dict(stack_capacity=1), ValueError, "stack_capacity"),
    (dict(guard_band=-1), ValueError, "guard_band"),
    (dict(depth_tolerance=0.0), ValueError, "depth_tolerance"),
    (dict(interleave=3), ValueError, "interleave"),
    (dict(resolution=0.3), ValueError, "resolution must be one of"),
    (dict(resolution=True), ValueError, "resolution must be one of"),
    (dict(bent_normals=True), ValueError, "need resolution=1.0"),
    (dict(interleave=True), ValueError, "interleave"),
    (dict(block_merge=1), TypeError, "block_merge must be True or False"),
    (dict(colour="red"), TypeError, "unknown"),
])
def test_bad_settings(settings, error, words):
    with pytest.raises(error, match=words):
        lsao_gl.ambient_obscurance(DEPTH, PROJ, ctx=object(), **settings)


@pytest.mark.parametrize("value", [0.0, -1.0, float("inf"), float("-inf"), float("nan")])
def test_radius_out_of_range_states_one_range(value):
    # -1 and inf used to state different ranges ("(0.0, inf]" and "must be finite")
    with pytest.raises(ValueError) as info:
        lsao_gl.Settings(radius=value)
    assert str(info.value) == f"radius must be in (0.0, inf), got {value}"


@pytest.mark.parametrize("matrix, words", [
    (np.eye(3), "4x4"),
    (np.zeros((4, 4)), "invertible"),
    (np.full((4, 4), np.nan), "non-finite"),
    ("projection", "4x4"),
    (np.array([[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, -1, -0.2], [0, 0, -1, 0]]), "perspective or orthographic"),
    (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, -0.2], [0, 0, 1, 0]]), "-z"),
])
def test_bad_projection(matrix, words):
    with pytest.raises((ValueError, TypeError), match=words):
        lsao_gl.ambient_obscurance(DEPTH, matrix, ctx=object())


@pytest.mark.parametrize("depth, error, words", [
    ([[0.5]], TypeError, "numpy array"),
    (np.full((8, 8), 1, np.int32), TypeError, "floating"),
    (np.zeros((8, 8, 2), np.float32), ValueError, "shape"),
    (np.zeros((0, 8), np.float32), ValueError, "empty"),
    (np.zeros(8, np.float32), ValueError, "shape"),
])
def test_bad_depth_arrays(depth, error, words):
    with pytest.raises(error, match=words):
        lsao_gl.ambient_obscurance(depth, PROJ, ctx=object())


def test_bad_normals_and_guard_band():
    with pytest.raises(ValueError, match="normals"):
        lsao_gl.ambient_obscurance(DEPTH, PROJ, normals=np.zeros((16, 16, 2), np.float32), ctx=object())
    with pytest.raises(ValueError, match="differ"):
        lsao_gl.ambient_obscurance(DEPTH, PROJ, normals=np.zeros((8, 16, 3), np.float32), ctx=object())
    with pytest.raises(ValueError, match="guard_band"):
        lsao_gl.ambient_obscurance(DEPTH, PROJ, guard_band=8, ctx=object())


def test_bad_context():
    with pytest.raises(TypeError, match="moderngl.Context"):
        lsao_gl.ambient_obscurance(DEPTH, PROJ, ctx=object())
    old = moderngl.Context.__new__(moderngl.Context)
    old.version_code, old._info = 330, {"GL_RENDERER": "fake 3.3"}
    with pytest.raises(ValueError, match="4.3"):
        lsao_gl.LSAOPass(old, (16, 16))
    with pytest.raises(ValueError, match="backend"):
        lsao_gl.create_context(backend="wgl")


@pytest.fixture()
def ao(ctx):
    with lsao_gl.LSAOPass(ctx, (16, 16)) as p:
        yield p


@pytest.mark.parametrize("make, error, words", [
    (lambda ctx: ctx.texture((16, 16), 1, dtype="f1"), ValueError, "float"),
    (lambda ctx: ctx.texture((16, 16), 3, dtype="f4"), ValueError, "1-channel"),
    (lambda ctx: ctx.texture((17, 16), 1, dtype="f4"), ValueError, "expected 16x16"),
    (lambda ctx: ctx.texture((16, 16), 4, dtype="f4", samples=4), ValueError, "1-channel"),   # MSAA depth is accepted
    (lambda ctx: ctx.buffer(reserve=64), TypeError, "moderngl.Texture"),
])
def test_bad_depth_textures(ctx, ao, make, error, words):
    obj = make(ctx)
    try:
        with pytest.raises(error, match=words):
            ao.run(obj, PROJ)
        assert ctx.error == "GL_NO_ERROR"
    finally:
        obj.release()


def test_bad_normal_textures(ctx, ao):
    depth = ctx.depth_texture((16, 16))
    bad = [ctx.texture((16, 16), 2, dtype="f4"), ctx.texture((8, 8), 3, dtype="f4"), ctx.depth_texture((16, 16))]
    try:
        for normals in bad:
            with pytest.raises(ValueError, match="normals"):
                ao.run(depth, PROJ, normals)
        with pytest.raises(ValueError, match="linear_depth"):
            ao.run(depth, PROJ, linear_depth=True)
        assert ctx.error == "GL_NO_ERROR"
    finally:
        for obj in bad + [depth]:
            obj.release()


@pytest.mark.parametrize("size", [(0, 4), (4, -1), (9000, 4), ("a", 4), (4.5, 4), None])
def test_bad_sizes(ctx, size):
    with pytest.raises((ValueError, TypeError), match="size"):
        lsao_gl.LSAOPass(ctx, size)
