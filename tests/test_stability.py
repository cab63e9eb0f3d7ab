"""Numerical stability: hard cases stay finite, bounded and right."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import lsao_gl
from lsao_gl.testing import analytic, numpy_twin
from lsao_gl.projection import perspective, with_guard_band

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")


def _ok(v):
    return np.isfinite(v).all() and v.min() >= 0.0 and v.max() <= 1.0


@pytest.mark.parametrize("tilt", [86, 87, 88, 89])
def test_planes_up_to_89_degrees(ctx, tilt):
    frame = analytic.plane_frame((80, 80), tilt, fov=1.6 * (90 - tilt))
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, radius=1.0, ctx=ctx)
    assert v.min() >= 0.99


@pytest.mark.parametrize("ratio", [1e3, 1e6])
def test_near_far_ratio(ctx, ratio):
    near = 0.01
    for reversed_z in (False, True):
        proj = perspective(60, 1.0, near, near * ratio, reversed_z=reversed_z)
        frame = analytic.plane_frame((64, 64), 40, projection=proj)
        v = lsao_gl.ambient_obscurance(frame.depth, proj, normals=frame.normals, radius=1.0, ctx=ctx)
        assert _ok(v)
        if reversed_z or ratio <= 1e3:
            # reversed Z keeps float32 window depth precise at any ratio
            assert v.min() >= 0.99, (ratio, reversed_z)


def test_geometry_far_away_scales(ctx):
    """The crease scaled by 1000 (wall at 4000 units, radius 500) gives the same AO."""
    frame, _, _, floor = analytic.crease_case((96, 96))
    a = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, radius=0.5, ctx=ctx)
    lin = np.where(np.isnan(frame.view_z), np.inf, -frame.view_z * 1000.0).astype(np.float32)
    b = lsao_gl.ambient_obscurance(lin, frame.projection, normals=frame.normals, linear_depth=True, radius=500.0,
                                   ctx=ctx)
    assert _ok(b) and np.abs(a - b)[floor].mean() < 2e-3 and b[floor].min() < 0.75   # measured 1e-5
    plane = analytic.plane_frame((64, 64), 30, distance=1e4, projection=perspective(60, 1, 10.0, 1e5))
    v = lsao_gl.ambient_obscurance(plane.depth, plane.projection, normals=plane.normals, radius=100.0, ctx=ctx)
    assert v.min() >= 0.99


def test_radius_from_sub_pixel_to_beyond_the_screen(ctx, demo_frame):
    means = []
    for r in (1e-5, 1e-3, 0.1, 1.0, 10.0, 1e3, 1e6):
        v = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, normals=demo_frame.normals,
                                       radius=r, ctx=ctx)
        assert _ok(v)
        means.append(v.mean())
    assert means[0] > 0.9999
    assert all(a >= b - 1e-3 for a, b in zip(means, means[1:]))     # more radius, more occlusion


@pytest.mark.parametrize("capacity", [2, 3, 16])      # 64, the largest, in test_reference_match
def test_depth_spikes_overflow_the_stack(ctx, capacity):
    rng = np.random.default_rng(3)
    lin = (5.0 + rng.random((48, 64)) * 3.0).astype(np.float32)       # a field of spikes
    proj = perspective(60, 64 / 48, 0.1, 100)
    s = lsao_gl.Settings(stack_capacity=capacity, radius=0.5)
    v = lsao_gl.ambient_obscurance(lin, proj, linear_depth=True, settings=None, ctx=ctx, stack_capacity=capacity,
                                   radius=0.5)
    ref = numpy_twin.reference_obscurance(numpy_twin.linearize(lin, proj, linear_depth=True), proj, s)
    assert _ok(v) and v.min() < 0.8
    assert np.mean(np.abs(v - ref) > 1e-3) < 0.01


def test_one_pixel_features(ctx):
    frame = analytic.plane_frame((64, 64), 0)
    lin = np.where(np.isnan(frame.view_z), np.inf, -frame.view_z).astype(np.float32)
    lin[32, 32] = 3.0                  # a one-pixel pillar 2 units in front of the plane
    lin[10, 50] = 4.999                # and a one-pixel bump
    v = lsao_gl.ambient_obscurance(lin, frame.projection, linear_depth=True, radius=0.5, ctx=ctx)
    assert _ok(v)
    assert v[32, 32] > 0.95            # its own pixel: nothing around it is above it


def test_no_halo_on_a_wall_far_behind_an_object(ctx):
    """An object 8 units in front of a wall: wall pixels next to its silhouette stay open."""
    size = (80, 60)
    scene = analytic.AnalyticScene([analytic.Plane((0, 0, -10), (0, 0, 1)), analytic.Box((-1, -1, -2.5), (1, 1, -2))])
    frame = scene.render(analytic.Camera(np.eye(4), perspective(60, size[0] / size[1], 0.1, 100)), size)
    for falloff, bound in (("quadratic", 1.0 - 1e-5), ("inverse_square", 0.99)):
        v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, radius=0.5,
                                       falloff=falloff, ctx=ctx)
        wall = frame.object_id == 0
        assert v[wall].min() >= bound, falloff


def test_guard_band_leaves_the_interior_unchanged(ctx):
    size, g = (64, 48), 10
    cam = analytic.default_camera(size)
    plain = analytic.demo_scene().render(cam, size)
    wide_cam = analytic.Camera(cam.view, with_guard_band(cam.projection, size, g))
    wide = analytic.demo_scene().render(wide_cam, (size[0] + 2 * g, size[1] + 2 * g))
    a = lsao_gl.ambient_obscurance(plain.depth, plain.projection, normals=plain.normals, radius=0.3,
                                   falloff="quadratic", ctx=ctx)
    b = lsao_gl.ambient_obscurance(wide.depth, wide_cam.projection, normals=wide.normals, radius=0.3,
                                   falloff="quadratic", guard_band=g, ctx=ctx)
    assert a.shape == b.shape
    inner = np.abs(a - b)[12:-12, 12:-12]
    assert np.mean(inner > 1e-3) < 0.01        # the interior is (all but) unchanged
    # at the edges the guard band adds the occluders just off screen
    assert np.abs(a - b).max() > 1e-3


SETTINGS = st.fixed_dictionaries({
    "directions": st.integers(1, 32).map(lambda k: 2 * k),
    "radius": st.floats(1e-4, 1e4),
    "falloff": st.sampled_from(["inverse_square", "quadratic"]),
    "line_spacing": st.floats(1.0, 8.0),
    "sample_spacing": st.integers(1, 8),
    "stack_capacity": st.integers(2, 64),
})
DEPTH_VALUES = st.one_of(st.floats(-2.0, 3.0, width=32), st.sampled_from([np.nan, np.inf, -np.inf, 0.0, 1.0, float(np.float32(1e30))]))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(depth=hnp.arrays(np.float32, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=24),
                        elements=DEPTH_VALUES),
       params=SETTINGS, linear=st.booleans(), use_normals=st.booleans())
def test_any_depth_any_settings_is_finite_and_bounded(ctx, depth, params, linear, use_normals):
    h, w = depth.shape
    normals = None
    if use_normals:
        normals = np.zeros((h, w, 3), np.float32)
        normals[..., 2] = 1.0
    finite = depth[np.isfinite(depth)]
    if not linear and finite.size and (finite.min() < 0 or finite.max() > 1):   # not window depth
        with pytest.raises(ValueError, match="linear_depth=True"):
            lsao_gl.ambient_obscurance(depth, perspective(60, w / h, 0.1, 100), normals=normals, ctx=ctx, **params)
        depth = np.where(np.isfinite(depth), np.clip(depth, 0, 1), depth)
    v = lsao_gl.ambient_obscurance(depth, perspective(60, w / h, 0.1, 100), normals=normals, linear_depth=linear,
                                   ctx=ctx, **params)
    assert v.shape == (h, w) and _ok(v)


def test_every_pass_is_deterministic(ctx, demo_frame):
    from test_accuracy import run
    from lsao_gl.bench.baselines import GTAOPass, HBAOPass, RayMarchReference
    for cls, kw in ((HBAOPass, {}), (GTAOPass, {}), (RayMarchReference, dict(azimuths=4, elevations=4, steps=16))):
        a, b = run(ctx, cls, demo_frame, **kw), run(ctx, cls, demo_frame, **kw)
        assert a.tobytes() == b.tobytes(), cls.__name__
