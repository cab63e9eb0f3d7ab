"""The plane and crease cases against their analytic values."""
import numpy as np
import pytest

import lsao_gl
from lsao_gl import analytic
from lsao_gl.projection import perspective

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


def crease_setup(size=(160, 160)):
    cam = analytic.Camera(analytic.look_at((0, 1.2, -1.5), (0, 0.3, -4.0)), perspective(60, 1, 0.05, 100))
    frame = analytic.crease_scene(-4.0).render(cam, size)
    ty, tx = np.mgrid[0:size[1], 0:size[0]]
    p = lsao_gl.Projection(frame.projection).view_position(tx, ty, np.nan_to_num(frame.view_z), size)
    inv = np.linalg.inv(cam.view)
    distance = (p @ inv[:3, :3].T + inv[:3, 3])[..., 2] + 4.0
    floor = (frame.object_id == 0) & (distance > 0.01) & (distance < 1.5)
    return frame, distance, floor


# Measured mean |V - exact| on floor pixels 0.01..1.5 from the wall (160x160, K = 16, R = 0.5,
# stack capacity 16); the bounds leave ~15 % headroom. Normals: given ("n") or from depth ("d").
CREASE = [("paper", "largest", "d", 0.0356), ("paper", "stack", "d", 0.0296),
          ("horizon", "largest", "n", 0.0360), ("horizon", "largest", "d", 0.0370),
          ("horizon", "stack", "n", 0.0266), ("horizon", "stack", "d", 0.0276),
          ("cosine", "largest", "n", 0.0422), ("cosine", "stack", "n", 0.0361), ("cosine", "stack", "d", 0.0393)]


def _crease_error(ctx, estimator, occluders, normals, capacity=16):
    frame, distance, floor = crease_setup()
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals if normals == "n" else None,
                                   radius=0.5, estimator=estimator, occluders=occluders, stack_capacity=capacity,
                                   ctx=ctx)
    table = np.geomspace(0.005, 1.6, 96)   # the integral is smooth in distance: interpolate
    exact = 1.0 - np.interp(distance[floor], table, analytic.crease_obscurance(table, 0.5, n=512))
    return v, floor, distance, np.abs(v[floor] - exact).mean()


@pytest.mark.parametrize("estimator, occluders, normals, measured", CREASE,
                         ids=[f"{e}-{o}-{n}" for e, o, n, _ in CREASE])
def test_crease_matches_integrated_obscurance(ctx, estimator, occluders, normals, measured):
    v, floor, distance, error = _crease_error(ctx, estimator, occluders, normals)
    assert error < measured * 1.15
    # Visibility falls monotonically toward the crease (means over distance bins).
    bins = np.digitize(distance[floor], np.linspace(0.01, 1.5, 16))
    means = [v[floor][bins == i].mean() for i in range(1, 16)]
    assert all(a <= b + 1e-4 for a, b in zip(means, means[1:]))
    assert means[0] < 0.75


@pytest.mark.parametrize("estimator", ["paper", "horizon", "cosine"])
def test_stack_error_falls_as_capacity_grows(ctx, estimator):
    errors = [_crease_error(ctx, estimator, "stack", "d", c)[3] for c in (16, 32, 64)]
    assert errors[0] > errors[1] > errors[2]
    # measured (horizon, normals from depth): 0.028 / 0.016 / 0.008


def test_crease_integral_limits():
    # Far from the wall nothing is occluded; at the wall the wall covers half the hemisphere.
    assert analytic.crease_obscurance(1e6, 0.5)[0] < 1e-6
    # Zero distance: F = 1 over the wall's half of the cosine-weighted hemisphere = 1/2.
    assert abs(analytic.crease_obscurance(1e-9, 0.5)[0] - 0.5) < 1e-3
