"""Every dispatch fits the context's work-group limits, at every size the settings accept, and
no pixel is left unwritten (the output is pre-filled with NaN)."""
import math

import numpy as np
import pytest

import lsao_gl
from lsao_gl import layout
from lsao_gl.compute_pass import coprime_stride, fold_groups
from lsao_gl.lsao_pass import record_margin
from lsao_gl.bench.baselines import HBAOPass
from lsao_gl.projection import perspective
from lsao_gl.testing import analytic

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")


def _run_checked(ctx, make, depth, projection, normals=None):
    h, w = depth.shape
    depth_tex = ctx.texture((w, h), 1, np.ascontiguousarray(depth, np.float32).tobytes(), dtype="f4")
    normal_tex = None if normals is None else ctx.texture((w, h), 3, normals.astype(np.float32).tobytes(), dtype="f4")
    with make((w, h)) as ao:
        ao.visibility.write(np.full((h, w), np.nan, np.float32).tobytes())
        ao.run(depth_tex, projection, normal_tex, linear_depth=True)
        v = ao.read()
        dispatches = dict(ao.dispatches)
    depth_tex.release()
    if normal_tex is not None:
        normal_tex.release()
    return v, dispatches


def _floor_with_box(w, h):
    """A receding floor with a box: some sky, some occlusion (linear depth)."""
    y = (np.arange(h) + 0.5) / h
    depth = np.where(y[:, None] < 0.6, 2.0 / np.maximum(0.6 - y[:, None], 1e-3), np.inf) * np.ones((1, w))
    depth[h // 4:h // 2, w // 3:w // 2] = np.minimum(depth[h // 4:h // 2, w // 3:w // 2], 4.0)
    return depth.astype(np.float32)


def test_fold_groups_stays_within_limits():
    assert fold_groups(100, (65535, 65535, 65535)) == (100, 1, 1)
    assert fold_groups(129600, (65535, 65535, 65535)) == (65535, 2, 1)   # 3840x2160 in 8x8 tiles
    x, y, _ = fold_groups(1 << 20, (65535, 65535, 65535))                 # 8192x8192
    assert x <= 65535 and y <= 65535 and x * y >= 1 << 20
    with pytest.raises(ValueError, match="exceed"):
        fold_groups(10, (3, 3, 3))


@pytest.mark.parametrize("n", [1, 2, 7, 64, 65535, 129600, 1 << 20, 3 * 5 * 7 * 11 * 13 * 17])
def test_scramble_is_a_bijection_without_32_bit_overflow(n):
    stride = coprime_stride(n)
    assert math.gcd(stride, n) == 1 and (n - 1) * stride < 2**32
    if n <= 1 << 20:
        assert len(set((np.arange(n, dtype=np.uint64) * stride % n).tolist())) == n


def test_folding_gives_the_same_result(ctx, monkeypatch):
    # A context whose limit is 9 groups along x folds every 1-D dispatch into rows.
    depth = _floor_with_box(64, 48)
    proj = perspective(60, 64 / 48, 0.1, 100)
    make = lambda size: lsao_gl.LSAOPass(ctx, size, radius=1.0)
    plain, _ = _run_checked(ctx, make, depth, proj)
    original = lsao_gl.LSAOPass.__init__

    def limited(self, *a, **kw):
        original(self, *a, **kw)
        self._group_limits = (9, 65535, 65535)
    monkeypatch.setattr(lsao_gl.LSAOPass, "__init__", limited)
    folded, _ = _run_checked(ctx, make, depth, proj)
    assert np.array_equal(plain, folded)


@pytest.mark.parametrize("size", [(8192, 16), (16, 8192)])
def test_thin_frames_at_the_size_limit(ctx, size):
    w, h = size
    v, dispatches = _run_checked(ctx, lambda s: lsao_gl.LSAOPass(ctx, s, radius=1.0, directions=4),
                                 _floor_with_box(w, h), perspective(60, w / h, 0.1, 100))
    assert np.isfinite(v).all() and v.min() >= 0 and v.max() <= 1
    assert dispatches["gather"] >= w * h


def test_4k_frame_is_complete(ctx):
    w, h = 3840, 2160
    # The demo scene ray-cast at 1920x1080, each texel repeated 2x2 (same projection).
    frame = analytic.demo_scene().render(analytic.default_camera((w // 2, h // 2)), (w // 2, h // 2))
    view_depth = np.where(np.isfinite(frame.view_z), -frame.view_z, np.inf).repeat(2, 0).repeat(2, 1)
    v, dispatches = _run_checked(ctx, lambda s: lsao_gl.LSAOPass(ctx, s, radius=0.5, directions=2, estimator="paper",
                                                                  occluders="largest"),
                                 view_depth, frame.projection)
    assert np.isfinite(v).all()
    assert (v < 0.99).any()                              # the box occludes: not a blank frame
    assert dispatches["gather"] >= w * h and (w * h + 63) // 64 > 65535   # it needed the fold


def test_per_pixel_peer_at_4k(ctx):
    w, h = 3840, 2160
    depth = _floor_with_box(w, h)
    normals = np.zeros((h, w, 3), np.float32)
    normals[..., 2] = 1.0
    v, _ = _run_checked(ctx, lambda s: HBAOPass(ctx, s, directions=1, steps=1), depth,
                        perspective(60, w / h, 0.1, 100), normals)
    assert np.isfinite(v).all()


# ---- records larger than one storage block -----------------------------------------------------

@pytest.mark.parametrize("settings", [{}, dict(directions=16, interleave=1), dict(interleave=4, line_spacing=2.0),
                                      dict(bent_normals=True), dict(estimator="paper")],
                         ids=["default", "one set", "4x4 sets", "bent normals", "paper"])
def test_records_in_bands_give_the_same_result(ctx, monkeypatch, settings):
    """A context whose GL_MAX_SHADER_STORAGE_BLOCK_SIZE holds the records of a third of the
    frame's rows (and the gather's margin) sweeps and gathers in row bands: the same bits as one
    band, every pixel written."""
    w, h = 96, 72
    depth = _floor_with_box(w, h)
    proj = perspective(60, w / h, 0.1, 100)
    frame = analytic.demo_scene().render(analytic.default_camera((w, h)), (w, h))
    make = lambda size: lsao_gl.LSAOPass(ctx, size, radius=1.0, **settings)
    for d, n in ((depth, None), (np.where(np.isnan(frame.view_z), np.inf, -frame.view_z).astype(np.float32),
                                 frame.normals)):
        whole, dispatches = _run_checked(ctx, make, d, proj if n is None else frame.projection, n)
        with make((w, h)) as probe:
            assert len(probe.record_bands) == 1
            margin = record_margin(probe.settings)
            limit = probe._records.size // h * (2 * margin + h // 3)     # bands of a third of the rows
        monkeypatch.setattr(lsao_gl.LSAOPass, "_storage_block_limit", lambda self: limit)
        with make((w, h)) as probe:
            bands = probe.record_bands
            assert len(bands) >= 3 and probe._records.size <= limit
        banded, banded_dispatches = _run_checked(ctx, make, d, proj if n is None else frame.projection, n)
        monkeypatch.undo()
        assert not np.isnan(banded).any()
        assert np.array_equal(whole, banded)
        assert banded_dispatches["sweep"] == len(bands) * dispatches["sweep"]


def test_records_that_fit_no_band_are_a_clear_error(ctx, monkeypatch):
    monkeypatch.setattr(lsao_gl.LSAOPass, "_storage_block_limit", lambda self: 4096)
    with pytest.raises(ValueError, match="GL_MAX_SHADER_STORAGE_BLOCK_SIZE"):
        lsao_gl.LSAOPass(ctx, (640, 360), radius=1.0)


@pytest.mark.parametrize("settings", [{}, dict(segment_length=9)], ids=["whole lines", "segmented"])
def test_the_backward_walk_skips_the_sky_beyond_the_surface(ctx, settings):
    """A wall between two bands of sky: the forward walk steps through each line's sky (it cannot
    know that no surface follows), the backward one only between the first and last surface
    receiver the forward one found, so the sky is stepped through about once per orientation,
    not twice; the result is that of a wall."""
    w, h, g = 48, 40, 4
    depth = np.full((h + 2 * g, w + 2 * g), np.inf, np.float32)
    depth[:, 20:36] = 5.0
    tex = ctx.texture((w + 2 * g, h + 2 * g), 1, depth.tobytes(), dtype="f4")
    try:
        with lsao_gl.LSAOPass(ctx, (w, h), guard_band=g, **settings) as ao:
            ao.count_work = True
            ao.run(tex, perspective(60, w / h, 0.1, 100), linear_depth=True)
            sky_steps = ao.work_counts()["sweep"]["sky_steps"]
            once = ao.settings.orientation_count * int(np.isinf(depth).sum())
            assert 0.5 * once < sky_steps <= once, (sky_steps, once)
            ao.count_work = False
            ao.run(tex, perspective(60, w / h, 0.1, 100), linear_depth=True)
            v = ao.read()
            assert v.min() >= 0.99 and np.all(v[:, :20 - g] == 1.0) and np.all(v[:, 36 - g:] == 1.0)
    finally:
        tex.release()


def _walked_receivers(ao) -> int:
    """The receivers the sweep's two walks visit on an input without sky, from the Python line
    layout: per segment, forward from its first receiver to the output's last one on the line,
    backward from its last to the output's first (lines without one in the output: none)."""
    s, total = ao.settings, 0
    for o in ao.orientations:
        sub = layout.sub_size(ao.input_size, o.cell, s.interleave)
        major, minor = sub if o.axis == 0 else sub[::-1]
        for j in range(o.line_count):
            lo, hi = o.samples(j, major, minor, s.sample_spacing, o.sample_phase)
            first, last = o.output_samples(j, ao.guard_band, ao.size, s.sample_spacing, s.interleave)
            for k0 in range(lo, hi + 1, ao.segments.length):
                k1 = min(k0 + ao.segments.length - 1, hi)
                if max(k0, first) <= min(k1, last):
                    total += (min(k1, last) - k0 + 1) + (k1 - max(k0, first) + 1)
    return total


@pytest.mark.parametrize("settings", [dict(dense_occluders=False), dict(dense_occluders=False, segment_length=9), {}],
                         ids=["receivers only", "segmented", "dense occluders"])
def test_work_counts_on_a_wall(ctx, settings):
    """The sweep's counters (LSAOPass.count_work) on a wall facing the camera: every output pixel
    is a receiver of one line per orientation of its set, both ways; the wall is one straight
    piece, so a receiver walks at most its two vertices. The samples are the receivers each walk
    visits: the guard band's only before the output's first on the line (forward) or after its
    last (backward), and none on lines that have no receiver in the output; dense occluders also
    sample each input texel between two receivers."""
    w, h, g = 48, 40, 4
    depth = np.full((h + 2 * g, w + 2 * g), 5.0, np.float32)
    tex = ctx.texture((w + 2 * g, h + 2 * g), 1, depth.tobytes(), dtype="f4")
    try:
        with lsao_gl.LSAOPass(ctx, (w, h), guard_band=g, **settings) as ao:
            ao.count_work = True
            ao.run(tex, perspective(60, w / h, 0.1, 100), linear_depth=True)
            counts = ao.work_counts()
            sweep = counts["sweep"]
            assert sweep["receivers"] == 2 * ao.settings.orientation_count * w * h
            assert sweep["receivers"] <= sweep["vertices_walked"] <= 2 * sweep["receivers"]
            assert sweep["vertices_rising"] <= sweep["vertices_walked"] and sweep["sky_steps"] == 0
            walked = _walked_receivers(ao)
            if ao.settings.samples_per_receiver == 1:
                assert sweep["samples"] == walked
            else:   # and the input texels between two receivers (but before a walk's first)
                assert abs(sweep["samples"] / walked - ao.settings.samples_per_receiver) < 0.1
            assert ("sweep_state" in counts) == ao.segments.segmented
            if ao.segments.segmented:    # the state stage replays the upkeep, receiving nothing
                assert counts["sweep_state"]["receivers"] == 0 and counts["sweep_state"]["samples"] > 0
            ao.count_work = False
            ao.run(tex, perspective(60, w / h, 0.1, 100), linear_depth=True)
            assert ao.read().min() >= 0.99
    finally:
        tex.release()
