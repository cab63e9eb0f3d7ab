"""The plane and crease cases against their analytic values."""
import numpy as np
import pytest

import lsao_gl
from lsao_gl.testing import analytic
from lsao_gl.projection import perspective

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")

TILTS = [0, 20, 40, 60, 70, 80, 85]


def _plane(tilt):
    # Narrow the view at steep tilts so the plane fills it (its horizon stays off screen).
    return analytic.plane_frame((96, 96), tilt, fov=min(60.0, 1.6 * (90 - tilt)))


@pytest.mark.parametrize("tilt", TILTS)
def test_plane_is_unoccluded_with_normals(ctx, tilt):
    frame = _plane(tilt)
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, radius=1.0, ctx=ctx)
    assert v[8:-8, 8:-8].min() >= 0.99
    assert v.min() >= 0.99   # the whole image: no edge darkening either


@pytest.mark.parametrize("tilt", [0, 20, 40, 60])
def test_plane_is_unoccluded_depth_only(ctx, tilt):
    frame = _plane(tilt)
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, radius=1.0, estimator="paper", ctx=ctx)
    assert v[8:-8, 8:-8].min() >= 0.99


@pytest.mark.parametrize("estimator", ["horizon", "cosine"])
@pytest.mark.parametrize("occluders", ["largest", "stack"])
@pytest.mark.parametrize("tilt", TILTS + [89])
def test_plane_is_unoccluded_in_every_normal_mode(ctx, estimator, occluders, tilt):
    frame = _plane(tilt)
    for normals in (frame.normals, None):      # given, and reconstructed from depth
        v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=normals, radius=1.0,
                                       estimator=estimator, occluders=occluders, ctx=ctx)
        assert v.min() >= 0.99


def test_depth_only_grazing_darkening_is_bounded(ctx):
    # The paper's fixed tangent darkens planes seen at grazing angles (algorithm.md 5b); it
    # must stay mild, and normals remove it (test above).
    v = lsao_gl.ambient_obscurance(_plane(85).depth, _plane(85).projection, radius=1.0, estimator="paper", ctx=ctx)
    assert 0.9 < v[8:-8, 8:-8].min() < 0.99
    # normals reconstructed from depth remove it in the other estimators
    for estimator in ("horizon", "cosine"):
        v = lsao_gl.ambient_obscurance(_plane(85).depth, _plane(85).projection, radius=1.0, estimator=estimator,
                                       ctx=ctx)
        assert v.min() >= 0.99


# Measured mean |V - exact| on floor pixels 0.01..1.5 from the wall (160x160, default K = 8 in
# 2x2 interleaved sets, R = 0.5, stack capacity 16); the bounds leave ~15 % headroom. Normals:
# given ("n") or from depth ("d"). (One set of K = 16: 0.0356 0.0067 0.0359 0.0357 0.0069 0.0069
# 0.0421 0.0088 0.0112: the interleaved receivers sit up to a pixel from their texel's centre.)
CREASE = [("paper", "largest", "d", 0.0359), ("paper", "stack", "d", 0.0074),
          ("horizon", "largest", "n", 0.0357), ("horizon", "largest", "d", 0.0355),
          ("horizon", "stack", "n", 0.0079), ("horizon", "stack", "d", 0.0078),
          ("cosine", "largest", "n", 0.0421), ("cosine", "stack", "n", 0.0092), ("cosine", "stack", "d", 0.0106)]


def _crease_error(ctx, estimator, occluders, normals, capacity=16):
    case = analytic.crease_case()
    v = lsao_gl.ambient_obscurance(case.frame.depth, case.frame.projection,
                                   normals=case.frame.normals if normals == "n" else None, radius=0.5,
                                   estimator=estimator, occluders=occluders, stack_capacity=capacity, ctx=ctx)
    return v, case, np.abs(v - case.exact)[case.floor].mean()


@pytest.mark.parametrize("estimator, occluders, normals, measured", CREASE,
                         ids=[f"{e}-{o}-{n}" for e, o, n, _ in CREASE])
def test_crease_matches_integrated_obscurance(ctx, estimator, occluders, normals, measured):
    v, case, error = _crease_error(ctx, estimator, occluders, normals)
    assert error < measured * 1.15
    # Visibility falls monotonically toward the crease (means over distance bins).
    floor = case.floor
    bins = np.digitize(case.distance[floor], np.linspace(0.01, 1.5, 16))
    means = [v[floor][bins == i].mean() for i in range(1, 16)]
    assert all(a <= b + 1e-4 for a, b in zip(means, means[1:]))
    assert means[0] < 0.75


def test_default_mode_meets_the_crease_target(ctx):
    # The target: <= 0.02 in the default mode (K = 8 in 2x2 interleaved sets), normals from depth.
    default = lsao_gl.Settings()
    assert (default.estimator, default.occluders, default.directions, default.interleave) == ("cosine", "stack", 8, 2)
    assert _crease_error(ctx, "cosine", "stack", "d")[2] <= 0.02


def test_crease_error_stays_as_capacity_grows(ctx):
    # Planes are one polyline entry each: the crease fits any capacity, so the error stays.
    errors = [_crease_error(ctx, "cosine", "stack", "d", c)[2] for c in (4, 16, 64)]
    assert errors[0] >= errors[1] - 1e-4 and abs(errors[1] - errors[2]) < 1e-4
    # measured 0.0122 / 0.0114 / 0.0114


def sphere_setup(size=(128, 128)):
    scene = analytic.AnalyticScene([analytic.Plane((0, 0, 0), (0, 1, 0)), analytic.Sphere((0, 0.8, -4.0), 0.8)])
    cam = analytic.Camera(analytic.look_at((0, 1.6, -0.5), (0, 0.5, -4.0)), perspective(50, 1, 0.05, 100))
    return scene.render(cam, size)


@pytest.mark.parametrize("estimator", ["paper", "horizon", "cosine"])
def test_stack_error_falls_as_capacity_grows(ctx, estimator):
    # A curved surface needs one polyline vertex per ~35 degrees: there capacity matters.
    # Scored against the screen-space ray march (the same height field, no line sweep).
    from lsao_gl.bench.baselines import RayMarchReference
    from test_accuracy import run
    frame = sphere_setup()
    ref = run(ctx, RayMarchReference, frame, radius=0.6, azimuths=16, elevations=16, steps=96)
    mask = ~np.isnan(frame.view_z)
    errors = [np.abs(run(ctx, lsao_gl.LSAOPass, frame, radius=0.6, estimator=estimator, stack_capacity=c)
                     - ref)[mask].mean() for c in (2, 4, 8, 16, 64)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[3] < 0.5 * errors[0]
    if estimator == "cosine":   # exact per slice: more of the polyline never hurts
        assert all(b <= a + 1e-4 for a, b in zip(errors, errors[1:]))
    # measured (cosine): 0.081 / 0.045 / 0.029 / 0.028 / 0.028


def test_crease_integral_limits():
    # Far from the wall nothing is occluded; at the wall the wall covers half the hemisphere.
    assert analytic.crease_obscurance(1e6, 0.5)[0] < 1e-6
    # Zero distance: F = 1 over the wall's half of the cosine-weighted hemisphere = 1/2.
    assert abs(analytic.crease_obscurance(1e-9, 0.5)[0] - 0.5) < 1e-3
