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
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, radius=1.0, ctx=ctx)
    assert v[8:-8, 8:-8].min() >= 0.99


def test_depth_only_grazing_darkening_is_bounded(ctx):
    # The paper's fixed tangent darkens planes seen at grazing angles (algorithm.md 5b); it
    # must stay mild, and normals remove it (test above).
    v = lsao_gl.ambient_obscurance(_plane(85).depth, _plane(85).projection, radius=1.0, ctx=ctx)
    assert 0.9 < v[8:-8, 8:-8].min() < 0.99


def crease_setup(size=(160, 160)):
    cam = analytic.Camera(analytic.look_at((0, 1.2, -1.5), (0, 0.3, -4.0)), perspective(60, 1, 0.05, 100))
    frame = analytic.crease_scene(-4.0).render(cam, size)
    ty, tx = np.mgrid[0:size[1], 0:size[0]]
    p = lsao_gl.Projection(frame.projection).view_position(tx, ty, np.nan_to_num(frame.view_z), size)
    inv = np.linalg.inv(cam.view)
    distance = (p @ inv[:3, :3].T + inv[:3, 3])[..., 2] + 4.0
    floor = (frame.object_id == 0) & (distance > 0.01) & (distance < 1.5)
    return frame, distance, floor


@pytest.mark.parametrize("use_normals, bound", [(False, 0.045), (True, 0.04)])
def test_crease_matches_integrated_obscurance(ctx, use_normals, bound):
    frame, distance, floor = crease_setup()
    normals = frame.normals if use_normals else None
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=normals, radius=0.5, ctx=ctx)
    table = np.geomspace(0.005, 1.6, 96)   # the integral is smooth in distance: interpolate
    exact = 1.0 - np.interp(distance[floor], table, analytic.crease_obscurance(table, 0.5, n=512))
    error = np.abs(v[floor] - exact).mean()
    # Measured: 0.035 depth only, 0.032 with normals (K = 16, 160 x 160, R = 0.5).
    assert error < bound
    # Visibility falls monotonically toward the crease (means over distance bins).
    bins = np.digitize(distance[floor], np.linspace(0.01, 1.5, 16))
    means = [v[floor][bins == i].mean() for i in range(1, 16)]
    assert all(a <= b + 1e-4 for a, b in zip(means, means[1:]))
    assert means[0] < 0.75


def test_crease_integral_limits():
    # Far from the wall nothing is occluded; at the wall the wall covers half the hemisphere.
    assert analytic.crease_obscurance(1e6, 0.5)[0] < 1e-6
    # Zero distance: F = 1 over the wall's half of the cosine-weighted hemisphere = 1/2.
    assert abs(analytic.crease_obscurance(1e-9, 0.5)[0] - 0.5) < 1e-3
