"""Strength: V -> V^p applied once, after V is final (interleaved or not), to every output that
carries V; the default leaves the pass's output as it was, bit for bit."""
import numpy as np
import pytest

import lsao_gl
from lsao_gl.lsao_pass import LSAOPass

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")


def _textures(ctx, frame):
    h, w = frame.depth.shape
    depth = ctx.texture((w, h), 1, frame.depth.astype(np.float32).tobytes(), dtype="f4")
    albedo = ctx.texture((w, h), 3, np.full((h, w, 3), 0.6, np.float32).tobytes(), dtype="f4")
    return depth, albedo


def _outputs(ao, h, w):
    bent = np.frombuffer(ao.bent_normals.read(), np.float16).reshape(h, w, 4).astype(np.float64)
    bounce = np.frombuffer(ao.multi_bounce.read(), np.float16).reshape(h, w, 4).astype(np.float64)
    return ao.read().astype(np.float64), bent, bounce


def test_default_strength_runs_no_extra_stage_and_changes_no_bit(ctx, demo_frame):
    depth, _ = _textures(ctx, demo_frame)
    h, w = demo_frame.depth.shape
    with LSAOPass(ctx, (w, h)) as ao:
        ao.run(depth, demo_frame.projection, linear_depth=False)
        default = ao.read()
        assert "lighting" not in ao.dispatches          # the last stage only runs when it has work
        ao.update(strength=2.0)
        ao.run(depth, demo_frame.projection, linear_depth=False)
        assert "lighting" in ao.dispatches
        ao.update(strength=1.0)
        ao.run(depth, demo_frame.projection, linear_depth=False)
        assert np.array_equal(ao.read(), default)
    depth.release()
    assert default.min() < 0.8                        # there is occlusion to change


@pytest.mark.parametrize("interleave", [1, 2, 4])
def test_strength_raises_the_same_v_everywhere(ctx, demo_frame, interleave):
    depth, albedo = _textures(ctx, demo_frame)
    h, w = demo_frame.depth.shape
    with LSAOPass(ctx, (w, h), interleave=interleave, bent_normals=True, multi_bounce=True) as ao:
        ao.run(depth, demo_frame.projection, linear_depth=False, albedo=albedo)
        v1, bent1, bounce1 = _outputs(ao, h, w)
        compiled = len(ao.shaders)
        for p in (2.0, 0.5, 3.0):
            ao.update(strength=p)
            ao.run(depth, demo_frame.projection, linear_depth=False, albedo=albedo)
            vp, bentp, bouncep = _outputs(ao, h, w)
            assert np.abs(vp - v1 ** p).max() < 1e-5 * max(1.0, p)
            assert np.abs(bentp[..., 3] - vp).max() < 2e-3                  # w: V^p, in half floats
            assert np.abs(bentp[..., :3] - bent1[..., :3]).max() == 0.0       # the direction is untouched
            assert np.abs(bouncep[..., 3] - vp).max() < 2e-3
            # the multi-bounce fit of V^p (it lightens: never below V^p)
            a, b, c = 2.0404 * 0.6 - 0.3324, -4.7951 * 0.6 + 0.6417, 2.7552 * 0.6 + 0.6903
            fit = np.maximum(vp, ((vp * a + b) * vp + c) * vp)
            assert np.abs(bouncep[..., 0] - fit).max() < 4e-3
        assert len(ao.shaders) == compiled           # a uniform: no program compiled for a new value
    depth.release()
    albedo.release()
    assert v1.min() < 0.8


def test_strength_through_the_functional_api(ctx, demo_frame):
    depth = demo_frame.depth.copy()
    depth[:, 50:] = 1.0                                 # sky stays 1
    v1 = lsao_gl.ambient_obscurance(depth, demo_frame.projection, ctx=ctx)
    v2 = lsao_gl.ambient_obscurance(depth, demo_frame.projection, strength=2.0, ctx=ctx)
    assert np.abs(v2 - v1.astype(np.float64) ** 2).max() < 1e-5
    assert (v2[:, 50:] == 1.0).all() and v2.min() < 0.5


@pytest.mark.parametrize("bad", [0.0, -1.0, 8.5, float("nan"), float("inf")])
def test_bad_strength_is_one_clear_error(bad):
    with pytest.raises(ValueError, match="strength must be"):
        lsao_gl.Settings(strength=bad)
