"""Reduced resolution (Settings.resolution 0.5 and 0.25, lsao_gl.reduced): the downsample and the
upsample against their float64 twin (lsao_gl.testing.reduced_twin), the reduced pass's frame,
open planes, silhouettes, creases and thin features against the full-resolution pass and a
naive bilinear upsample of the same reduced V, the optional stages, update() and lifetimes.

Inputs are small linear-depth textures (f4, ``linear_depth=True``), so that the GPU's view z is
exactly -depth and the twin starts from the very same numbers."""
import moderngl
import numpy as np
import pytest

import lsao_gl
from lsao_gl import LSAOPass, glstate
from lsao_gl.constants import SKY_Z
from lsao_gl.projection import Projection, orthographic, perspective, with_guard_band
from lsao_gl.shaders import ShaderLibrary
from lsao_gl.testing import analytic, numpy_twin
from lsao_gl.testing import reduced_twin as rt

# float32 GPU vs float64 twin, as the other twin tests. Measured over TWIN_CASES: reduced z 8e-7
# (relative), normals and planes 2e-7, V 1.1e-5. V's bound is the wider one: the upsample's plane
# ramp divides a plane distance by MERGE_PLANE_TOLERANCE * |p|, so the float32 rounding of
# n.p + w (~1e-7 |p|) is ~1e-5 of a tap's weight where the ramp is not 0 or 1.
REL = 1e-5
# float32 against float64: each of the upsample's 16 taps divides a plane distance by 1 % of the
# view distance, so rounding moves a tap's weight by about 1e-5 (3e-5 held for the 4 taps of a
# bilinear upsample; 4x the taps, 4x the bound)
V_TOL = 1.2e-4
WELL_AGREED = 0.05
# ... and at the pixels below WELL_AGREED: measured over TWIN_CASES at most 2.3e-4 (random
# normals; 1.6e-5 elsewhere), a bound 4x that
ILL_CONDITIONED_V_TOL = 1e-3


@pytest.fixture(scope="module")
def lib(ctx):
    library = ShaderLibrary(ctx)
    yield library
    library.release()


def make_pass(ctx, size, shaders=None, **settings) -> LSAOPass:
    return LSAOPass(ctx, size, shaders=shaders, **settings)


def textures(ctx, depth, normals=None, unorm=False):
    """An f4 linear-depth texture of ``depth`` ((H, W), inf = sky) and, optionally, a normal
    texture (f4 holding n, or 8-bit holding n * 0.5 + 0.5)."""
    h, w = depth.shape
    d = ctx.texture((w, h), 1, np.ascontiguousarray(depth, np.float32).tobytes(), dtype="f4")
    n = None
    if normals is not None:
        if unorm:
            n = ctx.texture((w, h), 3, encode_unorm(normals).tobytes(), dtype="f1")
        else:
            n = ctx.texture((w, h), 3, np.ascontiguousarray(normals, np.float32).tobytes(), dtype="f4")
    return d, n


def encode_unorm(normals):
    return np.clip(np.round((np.asarray(normals, np.float64) * 0.5 + 0.5) * 255.0), 0, 255).astype(np.uint8)


def run_pass(p, depth, projection, normals=None, unorm=False, **kw):
    d, n = textures(p.ctx, depth, normals, unorm)
    try:
        p.run(d, projection, n, linear_depth=True, **kw)
        return p.read().astype(np.float64)
    finally:
        d.release()
        if n is not None:
            n.release()


def ao(ctx, lib, depth, projection, normals=None, guard_band=0, **settings):
    size = (depth.shape[1] - 2 * guard_band, depth.shape[0] - 2 * guard_band)
    with make_pass(ctx, size, shaders=lib, guard_band=guard_band, **settings) as p:
        v = run_pass(p, depth, projection, normals)
        low = None
        if p.reduced is not None:
            low = read_stages(p)
        return v, low


def read_stages(p) -> dict:
    """The GPU's reduced-resolution intermediates, float64, GL rows; sky z as NaN."""
    r, inner = p.reduced, p.reduced.inner
    lw, lh = inner.input_size
    low_z = np.frombuffer(inner._view_z.read(), np.float32).reshape(lh, lw).astype(np.float64)
    normals = None
    if r._low_normals is not None:
        normals = np.frombuffer(r._low_normals.read(), np.float32).reshape(lh, lw, 4)[..., :3].astype(np.float64)
    words = np.frombuffer(r._low_planes.read(), np.uint32).reshape(lh, lw, 2)
    planes = rt.decode_planes(words, normals is not None)
    low_v = np.frombuffer(inner.visibility.read(), np.float32).reshape(inner.size[1], inner.size[0]).astype(np.float64)
    return dict(low_z=np.where(rt.is_sky(low_z), np.nan, low_z), planes=planes, words=words, normals=normals, low_v=low_v,
                low_guard=inner.guard_band, low_size=inner.size, n=r.n)


def view_z_of(depth):
    """What linearize.comp makes of a linear-depth f4 texel: -depth, NaN for sky."""
    d = np.asarray(depth, np.float32).astype(np.float64)
    return np.where(np.isfinite(d) & (d > 0), -d, np.nan)


# ---- synthetic inputs ----------------------------------------------------------------------

def projection_for(input_size, ortho):
    iw, ih = input_size
    if ortho:
        m = orthographic(3.0, iw / ih, 0.1, 100.0)
        m[0, 3], m[1, 3] = 0.05, -0.03            # off-centre
    else:
        m = perspective(55.0, iw / ih, 0.1, 100.0)
        m[0, 2], m[1, 2] = 0.08, -0.05            # off-centre
    return m


def render(prims, projection, input_size):
    frame = analytic.AnalyticScene(prims).render(analytic.Camera(np.eye(4), projection), input_size)
    depth = np.where(np.isnan(frame.view_z), np.inf, -frame.view_z).astype(np.float32)
    return depth, frame.normals.astype(np.float64)


def synthetic(case, input_size, ortho, seed=0):
    """(linear depth (H, W) float32, inf = sky; unit normals (H, W, 3) consistent with it, except
    for "random-normals" and "terraces" (random unit normals facing the eye); projection)."""
    iw, ih = input_size
    m = projection_for(input_size, ortho)
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:ih, 0:iw].astype(np.float64)
    if case == "plane":
        t = np.radians(40.0)
        depth, normals = render([analytic.Plane((0, 0, -6.0), (0, np.sin(t), np.cos(t)))], m, input_size)
    elif case == "step":        # two depths (a silhouette), a sky corner
        depth = np.where(x < 0.45 * iw, 5.0, 7.0).astype(np.float32)
        depth[int(0.7 * ih):, int(0.75 * iw):] = np.inf
        normals = np.broadcast_to([0.0, 0.0, 1.0], (ih, iw, 3)).copy()
    elif case == "box":         # a raised box on a floor, seen from above
        depth, normals = render([analytic.Plane((0, 0, -8.0), (0, 0, 1)),
                                 analytic.Box((-0.9, -0.7, -8.0), (0.6, 0.8, -6.5))], m, input_size)
    else:                       # smooth bumps, a hole to sky; normals from the depth (or random)
        a, b = rng.uniform(2.0, 4.0, 2)
        depth = (6.0 + 0.03 * x - 0.02 * y + 0.35 * np.sin(x / a + rng.uniform(0, 6)) * np.cos(y / b)).astype(np.float32)
        depth[ih // 3:ih // 3 + 4, iw // 2:iw // 2 + 5] = np.inf
        depth[ih // 2:, :iw // 4] -= 1.2        # a raised corner (a silhouette within the bumps)
        if case == "terraces":      # equal depths within blocks: the ties of both rules decide
            depth = (np.round(depth * 5.0) / 5.0).astype(np.float32)
        normals = numpy_twin.reconstruct_normals(view_z_of(depth), Projection(m))
        if case in ("random-normals", "terraces"):
            normals = rng.normal(size=(ih, iw, 3))
            normals[..., 2] = np.abs(normals[..., 2]) + 0.3
            normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    return depth, normals, m


# (case, normals, resolution, output size, guard band, orthographic)
TWIN_CASES = []
_SIZES = [(37, 29), (24, 31), (45, 26), (31, 24)]
for _i, (_case, _kind) in enumerate([(c, k) for c in ("plane", "step", "box", "bumps") for k in ("f4", "f1", "depth", "none")]
                                    + [("random-normals", "f4"), ("random-normals", "f1"), ("terraces", "f4"),
                                       ("terraces", "none")]):
    for _j, _res in enumerate((0.5, 0.25)):
        TWIN_CASES.append((_case, _kind, _res, _SIZES[(_i + _j) % 4], (0, 1, 3)[(_i + 2 * _j) % 3], (_i + _j) % 3 == 2))


def _twin_inputs(p, kind, normals):
    if kind == "f4":
        return rt.unit_normals(normals)
    if kind == "f1":
        return rt.unit_normals(encode_unorm(normals), unorm=True)
    if kind == "depth":      # the pass's own buffer of normals from depth (normals.comp)
        iw, ih = p.input_size
        return np.frombuffer(p._normals_from_depth.read(), np.float32).reshape(ih, iw, 4)[..., :3].astype(np.float64)
    return None


@pytest.mark.parametrize("case,kind,res,size,guard,ortho", TWIN_CASES,
                         ids=[f"{c}-{k}-{r}-{s[0]}x{s[1]}-g{g}-{'ortho' if o else 'persp'}" for c, k, r, s, g, o in TWIN_CASES])
def test_downsample_and_upsample_match_the_twin(ctx, lib, case, kind, res, size, guard, ortho):
    input_size = (size[0] + 2 * guard, size[1] + 2 * guard)
    depth, normals, m = synthetic(case, input_size, ortho)
    estimator = "paper" if kind == "none" else "cosine"
    with make_pass(ctx, size, shaders=lib, guard_band=guard, resolution=res, estimator=estimator, radius=3.0,
                   dense_occluders=True) as p:
        v = run_pass(p, depth, m, normals if kind in ("f4", "f1") else None, unorm=kind == "f1")
        gpu = read_stages(p)
        n_in = _twin_inputs(p, kind, normals)
        tol = p.settings.depth_tolerance
        assert p.reduced.inner.input_size == rt.low_input_size(input_size, guard, gpu["n"])
    vz = view_z_of(depth)
    low_z, low_n, planes = rt.downsample(vz, n_in, m, gpu["n"], tol, guard)
    assert low_z.shape == gpu["low_z"].shape
    sky = np.isnan(low_z)
    assert np.array_equal(sky, np.isnan(gpu["low_z"]))
    assert (~sky).sum() > 0.5 * sky.size
    assert np.max(np.abs(gpu["low_z"][~sky] - low_z[~sky]) / np.abs(low_z[~sky])) < REL
    if kind == "none":
        assert gpu["normals"] is None and low_n is None
    else:
        assert np.abs(gpu["normals"] - low_n).max() < REL
    # the planes: the normal's 16-bit codes (one step apart where float32 and float64 round a
    # tie differently), the offset of the stored normal
    same = np.ones(sky.shape, bool)
    if low_n is not None:
        codes = np.stack([gpu["words"][..., 1] & 0xFFFF, gpu["words"][..., 1] >> 16], axis=-1).astype(np.int64)
        own = rt.encode_normal(low_n)
        assert np.abs(codes - own)[~sky].max() <= 1
        same = (codes == own).all(axis=-1)
        assert same[~sky].mean() > 0.9
    assert np.abs(gpu["planes"][..., :3] - planes[..., :3])[~sky & same].max() < REL
    assert np.max(np.abs(gpu["planes"][~sky & same, 3] - planes[~sky & same, 3]) / np.abs(low_z[~sky & same])) < REL
    assert np.array_equal(gpu["planes"][sky], np.broadcast_to([0.0, 0.0, 0.0, SKY_Z], (sky.sum(), 4)))
    # the upsample, from the GPU's own planes and reduced V (isolating it), and from the twin's planes
    args = (m, gpu["n"], guard, gpu["low_guard"], gpu["low_size"])
    mine = rt.upsample(vz, n_in, gpu["planes"], gpu["low_v"], *args)
    assert v.shape == mine.shape == (size[1], size[0])
    assert np.abs(v - mine).max() < V_TOL
    # the twin's planes where its normal codes are the GPU's (elsewhere one step apart, as asserted
    # above: a step moves an agreement on the normal ramp's slope by more than V_TOL), except at
    # pixels whose only agreeing taps barely agree (a total under WELL_AGREED, more than 0: every
    # agreement near the ramps' ends, where float32's rounding of a plane moves their ratio by far
    # more than its own size; a total of 0 is the fallback's, smooth in the planes)
    twin_planes = np.where(same[..., None], planes, gpu["planes"])
    taps, _ = rt.tap_weights(vz, n_in, gpu["planes"], *args)
    total = sum(bil * agree for _, _, bil, agree, _ in taps)
    conditioned = (total == 0.0) | (total >= WELL_AGREED)
    assert conditioned.mean() > 0.75
    diff = np.abs(v - rt.upsample(vz, n_in, twin_planes, gpu["low_v"], *args))
    assert diff[conditioned].max() < V_TOL
    assert diff.max() < ILL_CONDITIONED_V_TOL
    assert gpu["low_v"].min() < 0.99 or case == "plane"      # something to carry across


def test_the_twin_follows_the_shader_rules():
    """The twin's own rules on hand-made blocks, so that the twin cannot agree with a shader that
    drifted by drifting the same way: nearest = largest z, odd blocks the farthest within the
    tolerance where the centre's ray meets its plane (else the nearest), ties to the first in
    row-major order, blocks past the edge sky, the no-normals
    mean affine depth only when the whole block is on the surface; the upsample's fallback."""
    m = perspective(60.0, 1.0, 0.1, 100.0)
    z = np.full((4, 5), -5.0)
    z[0:2, 0:2] = [[-5.0, -5.2], [-5.4, -5.4]]      # block (0, 0): even
    z[0:2, 2:4] = [[-5.0, -5.2], [-5.4, -5.4]]      # block (1, 0): odd, a tie for the farthest
    z[2:4, 0:2] = [[-5.0, -9.0], [-5.1, np.nan]]    # block (0, 1): odd, a far texel and sky
    mean = 1.0 / np.mean(1.0 / np.array([-5.0, -5.2, -5.4, -5.4]))
    low_z, low_n, planes = rt.downsample(z, None, m, 2, 0.1)       # width 5: blocks (2, *) half past the edge
    assert low_z.shape == (2, 3) and low_n is None
    assert low_z[0, 0] == pytest.approx(mean, rel=1e-12) and low_z[0, 1] == pytest.approx(mean, rel=1e-12)
    assert low_z[1, 0] == -5.1                      # 2 of 4 on the surface: the chosen (farthest) texel's z
    assert low_z[0, 2] == -5.0 and low_z[1, 2] == -5.0     # half past the edge: the texels inside
    assert np.array_equal(planes[1, 0], [0.0, 0.0, 1.0, 5.1])
    n = np.broadcast_to([0.0, 0.0, 1.0], (4, 5, 3)).copy()
    # texel (2, 1)'s plane tilted about the line from its point to block (1, 0)'s centre at its depth,
    # so that the centre's ray meets it there
    offset = rt.view_position(3.0, 1.0, -5.4, m, (5, 4)) - rt.view_position(2.5, 1.5, -5.4, m, (5, 4))
    meets = np.array([offset[1], -offset[0], 0.5 * np.hypot(offset[0], offset[1])])
    n[1, 2], n[1, 3], n[2, 2] = meets / np.linalg.norm(meets), (0.6, 0.0, 0.8), (0.0, -0.6, 0.8)
    low_z, low_n, planes = rt.downsample(z, n, m, 2, 0.1)
    assert np.array_equal(low_n[0, 1], n[1, 2])     # odd: the first of the two farthest, texel (2, 1)
    assert low_z[0, 1] == pytest.approx(-5.4, rel=1e-12)
    tilted = n.copy()
    tilted[1, 2] = (0.0, 0.6, 0.8)                  # its plane misses the centre's ray: the nearest instead
    low_z_t, low_n_t, _ = rt.downsample(z, tilted, m, 2, 0.1)
    assert np.array_equal(low_n_t[0, 1], n[0, 2]) and low_z_t[0, 1] == pytest.approx(-5.0, rel=1e-12)   # the nearest's
    assert np.array_equal(low_n[1, 1], n[2, 2])     # even, four equal: the first, texel (2, 2)
    assert low_z[1, 0] == pytest.approx(-5.1, rel=1e-12)     # on the chosen plane z = -5.1
    for (j, i) in ((0, 1), (1, 1)):                  # the plane passes through the block centre's point
        q = rt.block_centre_position(i, j, low_z[j, i], m, 2, (5, 4))
        assert abs(planes[j, i, :3] @ q + planes[j, i, 3]) < 1e-12
        assert np.linalg.norm(planes[j, i, :3] - low_n[j, i]) < 1e-4       # the stored (16-bit) normal
    assert np.array_equal(low_n[1, 0], [0.0, 0.0, 1.0])
    low_z, low_n, planes = rt.downsample(np.full((2, 2), np.nan), n[:2, :2], m, 2, 0.1)
    assert np.isnan(low_z).all() and np.array_equal(planes[0, 0], [0, 0, 0, SKY_Z])
    assert np.array_equal(low_n[0, 0], [0.0, 0.0, 1.0])
    # the upsample on a plane z = -5, 4 x 2 pixels, two reduced texels of V 0.25 and 0.75
    vz, low_v = np.full((2, 4), -5.0), np.array([[0.25, 0.75]])
    pl = np.array([[[0, 0, 1.0, 5.0], [0, 0, 1.0, 5.5]]])          # the second tap: 0.5 off the plane
    v = rt.upsample(vz, None, pl, low_v, m, 2, 0, 0, (2, 1))
    assert 0.25 < v[0, 2] < 0.25 + 1e-5                             # the off-plane tap weighs ~0
    # both on the plane: the tent two texels wide, taps past the edge clamped to it. Pixel 1 sits
    # a quarter texel right of texel 0: taps -1..2 weigh 3/8, 7/8, 5/8, 1/8 (texels 0, 0, 1, 1)
    on = np.array([[[0, 0, 1.0, 5.0], [0, 0, 1.0, 5.0]]])
    v = rt.upsample(vz, None, on, low_v, m, 2, 0, 0, (2, 1))
    assert v[0, 1] == pytest.approx((0.25 * 1.25 + 0.75 * 0.75) / 2.0, rel=1e-9)
    assert v[0, 0] == pytest.approx((0.25 * 1.625 + 0.75 * 0.375) / 2.0, rel=1e-9)
    pl = np.array([[[0, 0, 1.0, 5.3], [0, 0, 1.0, 7.0]]])          # neither agrees: the fallback terms
    v = rt.upsample(vz, None, pl, low_v, m, 2, 0, 0, (2, 1))
    tol = 0.01 * np.linalg.norm(rt.view_position(1.5, 0.5, -5.0, m, (4, 2)))
    f0, f1 = 1.25 / (1.0 + 0.3 / tol), 0.75 / (1.0 + 2.0 / tol)
    assert v[0, 1] == pytest.approx((0.25 * f0 + 0.75 * f1) / (f0 + f1), rel=1e-12)
    n_up = np.broadcast_to([0.0, 0.0, 1.0], (2, 4, 3))
    pl = np.array([[[0, 0, 1.0, 5.0], [0.0, 0.6, 0.8, 4.0]]])       # near the pixels, its normal 37 degrees off
    v = rt.upsample(vz, n_up, pl, low_v, m, 2, 0, 0, (2, 1))
    assert 0.25 < v[0, 2] < 0.25 + 1e-5                             # the normal ramp: cos 0.8 weighs 0


# ---- the reduced pass's frame ---------------------------------------------------------------

@pytest.mark.parametrize("res", [0.5, 0.25])
@pytest.mark.parametrize("ortho", [False, True])
def test_reduced_texels_lie_at_their_blocks_centres(ctx, lib, res, ortho):
    for guard in (0, 1, 2, 3):
        for size in ((23, 17), (30, 25)):
            input_size = (size[0] + 2 * guard, size[1] + 2 * guard)
            depth, normals, m = synthetic("bumps", input_size, ortho)
            with make_pass(ctx, size, shaders=lib, guard_band=guard, resolution=res) as p:
                run_pass(p, depth, m, normals)
                inner = p.reduced.inner
                frame = p.reduced.projection       # the projection the reduced stages ran on
                gpu = read_stages(p)
                n = p.reduced.n
                assert inner.input_size == rt.low_input_size(input_size, guard, n)
                assert p.reduced.ndc_scale == pytest.approx(rt.ndc_scale(input_size, guard, n), rel=1e-12)
            lw, lh = inner.input_size
            j, i = np.mgrid[0:lh, 0:lw]
            for z in (-0.5, -3.0, -40.0):
                mine = rt.block_centre_position(i, j, z, m, n, input_size)
                theirs = frame.view_position(i, j, z, (lw, lh))
                assert np.max(np.linalg.norm(theirs - mine, axis=-1) / np.linalg.norm(mine, axis=-1)) < 1e-6
            # the GPU's reduced z, placed by the reduced frame, lies on the GPU's own tangent planes
            ok = ~np.isnan(gpu["low_z"])
            q = frame.view_position(i, j, np.nan_to_num(gpu["low_z"]), (lw, lh))
            off = np.abs(np.sum(gpu["planes"][..., :3] * q, axis=-1) + gpu["planes"][..., 3])
            assert np.max(off[ok] / np.linalg.norm(q[ok], axis=-1)) < REL


# ---- analytic: open planes ------------------------------------------------------------------

def plane_ao(ctx, lib, size, tilt, ortho, res, normals=True, half_height=3.0):
    aspect = size[0] / size[1]
    proj = orthographic(half_height, aspect, 0.1, 100.0) if ortho else perspective(50.0, aspect, 0.1, 100.0)
    frame = analytic.plane_frame(size, tilt, projection=proj)
    assert not np.isnan(frame.view_z).any()
    depth = np.where(np.isnan(frame.view_z), np.inf, -frame.view_z)
    return ao(ctx, lib, depth, proj, frame.normals if normals else None, resolution=res)


@pytest.mark.parametrize("res", [0.5, 0.25])
@pytest.mark.parametrize("ortho", [False, True])
@pytest.mark.parametrize("tilt,size", [(0, (57, 43)), (0, (24, 31)), (50, (96, 96))])
def test_open_plane_stays_unoccluded(ctx, lib, res, ortho, tilt, size):
    """An open plane seen from above (and tilted 50 degrees, where the blocks' texels all lie
    within the depth tolerance of each other): V >= 0.99 everywhere, app normals or from depth."""
    for normals in (True, False):
        v, low = plane_ao(ctx, lib, size, tilt, ortho, res, normals, half_height=3.0 if tilt == 0 else 2.0)
        assert v.min() >= 0.99, (normals, v.min())
        assert low["low_v"].min() >= 0.99


@pytest.mark.parametrize("res", [0.5, 0.25])
def test_open_plane_near_and_steep_stays_unoccluded(ctx, lib, res):
    v, low = plane_ao(ctx, lib, (57, 43), 50, True, res)
    assert v.min() >= 0.99, v.min()


# ---- no leak across silhouettes, creases; thin features --------------------------------------

def dilate(mask, steps):
    for _ in range(steps):
        p = np.pad(mask, 1)
        mask = (p[1:-1, 1:-1] | p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
                | p[:-2, :-2] | p[2:, 2:] | p[:-2, 2:] | p[2:, :-2])
    return mask


def compare_sides(ctx, lib, depth, normals, proj, guard, masks, **settings):
    """Per (resolution, mask name): (max |reduced - full|, max |naive bilinear - full|, mean full
    V, max reduced V - max full V) over the mask's pixels. Every texel is swept (dense
    occluders), so that a feature one or two pixels wide occludes its surroundings at every
    resolution: these scenes test the upsample's edges, not which texels a set samples."""
    settings = {"dense_occluders": True, **settings}
    full, _ = ao(ctx, lib, depth, proj, normals, guard_band=guard, resolution=1.0, **settings)
    out = {}
    for res in (0.5, 0.25):
        v, low = ao(ctx, lib, depth, proj, normals, guard_band=guard, resolution=res, **settings)
        naive = rt.bilinear_upsample(low["low_v"], low["n"], v.shape[::-1], guard, low["low_guard"])
        for name, m in masks.items():
            out[res, name] = (np.abs(v - full)[m].max(), np.abs(naive - full)[m].max(), full[m].mean(),
                              v[m].max() - full[m].max())
    return out


def box_scene(ortho, size=(64, 64), guard=2):
    proj = orthographic(5.0, 1.0, 0.1, 100.0) if ortho else perspective(60.0, 1.0, 0.1, 100.0)
    proj = with_guard_band(proj, size, guard)
    input_size = (size[0] + 2 * guard, size[1] + 2 * guard)
    frame = analytic.AnalyticScene([analytic.Plane((0, 0, -10.0), (0, 0, 1)),
                                    analytic.Box((-2.3, -2.1, -10.0), (2.1, 2.2, -8.5))]).render(
        analytic.Camera(np.eye(4), proj), input_size)
    depth = np.where(np.isnan(frame.view_z), np.inf, -frame.view_z)
    ids = frame.object_id[guard:-guard, guard:-guard]
    top = (ids == 1) & (frame.normals[guard:-guard, guard:-guard, 2] > 0.99)
    floor = ids == 0
    return depth, frame.normals, proj, guard, top & dilate(floor, 2), floor & dilate(ids == 1, 2)


@pytest.mark.parametrize("ortho", [False, True])
def test_no_leak_across_a_silhouette(ctx, lib, ortho):
    """A raised box (its top open: V = 1) over a floor, from above. Within 2 px of the outline the
    reduced result stays near the full-resolution one on each side; a bilinear upsample of the
    same reduced V does not. Measured (perspective / orthographic): top 0.000 / 0.000 off at both
    resolutions, naive 0.035 / 0.045; floor at 0.5 0.071 / 0.085 off, naive 0.131 / 0.194."""
    depth, normals, proj, guard, near_top, near_floor = box_scene(ortho)
    out = compare_sides(ctx, lib, depth, normals, proj, guard, dict(top=near_top, floor=near_floor), radius=1.5)
    for res in (0.5, 0.25):
        red, naive, full, _ = out[res, "top"]
        assert full > 0.999
        assert red < 0.01 and naive > 0.03, (res, red, naive)
    # the floor beside the box darkens toward its foot faster than the reduced texels resolve
    # (they lie a pixel or two farther out): a bound of the resolution's, not of a leak
    red, naive, full, lighter = out[0.5, "floor"]
    assert full < 0.9
    assert red < 0.1 and naive > 0.12, (red, naive)
    assert lighter < 0.015, lighter         # no floor pixel takes the box top's V (1)


@pytest.mark.parametrize("ortho", [False, True])
def test_no_leak_across_a_silhouette_far_side_at_a_quarter(ctx, lib, ortho):
    """As at 0.5 (above): no floor pixel within 2 px of the box takes the box top's V. With 2 x 2
    taps, 24 floor pixels had none on the floor (their own block and its neighbour toward the box
    both kept the box): V 1.000 where the full resolution gives 0.79 to 0.86, lighter than its
    lightest by 0.14 to 0.21. With 4 x 4 taps they find floor taps up to two reduced texels (8 px)
    out, whose contact shadow is fainter: at most 0.03 lighter, measured."""
    depth, normals, proj, guard, near_top, near_floor = box_scene(ortho)
    out = compare_sides(ctx, lib, depth, normals, proj, guard, dict(floor=near_floor), radius=1.5)
    red, naive, full, lighter = out[0.25, "floor"]
    assert lighter < 0.05, (lighter, red)


@pytest.mark.parametrize("app_normals", [True, False])
def test_no_leak_across_a_crease(ctx, lib, app_normals):
    """A ledge (its top open: V = 1) meeting its front face (darkened by the floor below) at a
    90-degree edge: the depth is continuous across it (both faces within the tolerance), the
    normals differ. Within 2 px of the edge the reduced result stays near the full-resolution V
    of each face; a bilinear upsample of the same reduced V mixes the faces. The view is narrow
    enough (a pixel ~0.8 % of the view distance) that the upsample's plane test alone
    (MERGE_PLANE_TOLERANCE, 1 %) cannot tell the faces apart next to the edge: its normal test
    must. (At the ledge's concave foot both faces darken alike toward the corner: there the
    resolution, not a leak, dominates the difference, as much for the naive upsample.)"""
    size, guard = (64, 64), 2
    input_size = (size[0] + 2 * guard, size[1] + 2 * guard)
    proj = with_guard_band(perspective(30.0, 1.0, 0.05, 100.0), size, guard)
    cam = analytic.Camera(analytic.look_at((0, 2.0, -1.0), (0, 0.3, -4.0)), proj)
    frame = analytic.AnalyticScene([analytic.Plane((0, 0, 0), (0, 1, 0)),
                                    analytic.Box((-6, 0, -12), (6, 0.4, -4))]).render(cam, input_size)
    depth = np.where(np.isnan(frame.view_z), np.inf, -frame.view_z)
    ids = frame.object_id[guard:-guard, guard:-guard]
    up = frame.normals[guard:-guard, guard:-guard, 1] > 0.5
    top, front = (ids == 1) & up, (ids == 1) & ~up
    assert top.sum() > 500 and front.sum() > 500
    out = compare_sides(ctx, lib, depth, frame.normals if app_normals else None, proj, guard,
                        dict(top=top & dilate(front, 2), front=front & dilate(top, 2)), radius=1.0)
    # With normals from depth the full-resolution front face is lighter by its edge (0.90 in the
    # band, 0.81 with the app's): the faces differ too little there for the naive upsample to
    # fail, so only the reduced result's bounds are asserted. On the front face the naive
    # upsample mixes little either way (0.03 with the app's normals: the blocks across the edge
    # keep the top, whose V the front's own taps outweigh), so only the top shows a leak.
    for res in (0.5, 0.25):
        red, naive, full, _ = out[res, "top"]
        assert full > 0.995            # (normals from depth: 0.998 at the edge's own pixels)
        assert red < 0.02 and (naive > 0.03 or not app_normals), (res, red, naive)
    red, naive, full, _ = out[0.5, "front"]
    assert full < (0.85 if app_normals else 0.92)
    assert red < 0.06, (red, naive)


@pytest.mark.parametrize("ortho", [False, True])
@pytest.mark.parametrize("width", [1, 2])
def test_a_thin_fin_keeps_its_own_ao(ctx, lib, ortho, width):
    """A fin one or two output pixels wide standing on a floor, from above, at every alignment
    with the blocks: its pixels keep the fin's own V (open top, 1), not the darker floor's."""
    size, guard = (48, 40), 3
    iw, ih = size[0] + 2 * guard, size[1] + 2 * guard
    proj = orthographic(4.0, iw / ih, 0.1, 100.0) if ortho else perspective(50.0, iw / ih, 0.1, 100.0)
    normals = np.broadcast_to([0.0, 0.0, 1.0], (ih, iw, 3)).copy()
    naive_worst = {0.5: 0.0, 0.25: 0.0}
    for offset in range(4):
        depth = np.full((ih, iw), 10.0)
        x0 = 24 + offset
        depth[:, x0:x0 + width] = 9.0
        fin = np.zeros((size[1], size[0]), bool)
        fin[:, x0 - guard:x0 - guard + width] = True
        beside = dilate(fin, 2) & ~fin
        out = compare_sides(ctx, lib, depth, normals, proj, guard, dict(fin=fin, beside=beside), radius=1.5)
        assert out[0.5, "beside"][2] < 0.85                     # the floor beside it is darker
        for res in (0.5, 0.25):
            red, naive, full, _ = out[res, "fin"]
            assert full > 0.999
            assert red < 0.01, (offset, res, red)
            naive_worst[res] = max(naive_worst[res], naive)
    assert min(naive_worst.values()) > 0.03, naive_worst


# ---- the optional stages at a reduced resolution ---------------------------------------------

def demo(size, guard=0):
    cam = analytic.default_camera(size)
    wide = analytic.Camera(cam.view, with_guard_band(cam.projection, size, guard))
    frame = analytic.demo_scene().render(wide, (size[0] + 2 * guard, size[1] + 2 * guard))
    return np.where(np.isnan(frame.view_z), np.inf, -frame.view_z).astype(np.float32), frame.normals, wide.projection


def test_guard_band_and_shapes(ctx, lib):
    size, guard = (41, 30), 5
    depth, normals, proj = demo(size, guard)
    for res in (0.5, 0.25):
        v, low = ao(ctx, lib, depth, proj, normals, guard_band=guard, resolution=res)
        n = round(1 / res)
        assert v.shape == (size[1], size[0])
        assert low["low_guard"] == guard // n
        low_size = rt.low_input_size((size[0] + 2 * guard, size[1] + 2 * guard), guard, n)
        assert low["low_v"].shape == (low_size[1] - 2 * (guard // n), low_size[0] - 2 * (guard // n))
        assert np.isfinite(v).all() and v.min() >= 0.0 and v.max() <= 1.0 and v.min() < 0.9


_MS_VERTEX = "#version 430\nin vec2 in_pos; void main() { gl_Position = vec4(in_pos, 0.0, 1.0); }"
_MS_FRAGMENT = """#version 430
uniform sampler2D u_src; out float out_depth;
void main() {
    float d = texelFetch(u_src, ivec2(gl_FragCoord.xy), 0).r;
    // sample 0 the nearest; odd samples of every other column sky (0: linear depth <= 0)
    out_depth = gl_SampleID == 0 ? d : ((gl_SampleID & 1) == 1 && (int(gl_FragCoord.x) & 1) == 1) ? 0.0
              : d * (1.0 + 0.2 * float(gl_SampleID));
}"""


def msaa_depth(ctx, depth, samples):
    """A multisampled R32F linear-depth texture whose nearest sample per pixel is ``depth``."""
    h, w = depth.shape
    src = ctx.texture((w, h), 1, np.ascontiguousarray(np.where(np.isfinite(depth), depth, 0.0), np.float32).tobytes(),
                      dtype="f4")
    target = ctx.texture((w, h), 1, dtype="f4", samples=samples)
    program = ctx.program(vertex_shader=_MS_VERTEX, fragment_shader=_MS_FRAGMENT)
    vbo = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], np.float32).tobytes())
    vao = ctx.vertex_array(program, [(vbo, "2f", "in_pos")])
    fbo = ctx.framebuffer([target])
    with glstate.kept_bindings(ctx), glstate.kept_framebuffer(ctx):
        fbo.use()
        src.use(0)
        program["u_src"].value = 0
        vao.render(moderngl.TRIANGLES)
    for obj in (fbo, vao, vbo, program, src):
        obj.release()
    return target


@pytest.mark.parametrize("samples", [2, 4])
def test_msaa_depth_equals_its_nearest_samples(ctx, lib, samples):
    size = (40, 30)
    depth, normals, proj = demo(size)
    reference, _ = ao(ctx, lib, np.where(np.isfinite(depth), depth, np.inf), proj, resolution=0.5)
    target = msaa_depth(ctx, depth, samples)
    try:
        with make_pass(ctx, size, shaders=lib, resolution=0.5) as p:
            p.run(target, proj, linear_depth=True)
            v = p.read()
    finally:
        target.release()
    assert np.isfinite(v).all() and 0.0 <= v.min() and v.max() <= 1.0 and v.min() < 0.9
    assert np.array_equal(v, reference)


def test_multi_bounce_and_strength(ctx, lib):
    size = (40, 30)
    depth, normals, proj = demo(size)
    h, w = depth.shape
    albedo = np.array([0.0, 0.5, 1.0], np.float32)
    d, nt = textures(ctx, depth, normals)
    al = ctx.texture((w, h), 3, np.broadcast_to(albedo, (h, w, 3)).copy().tobytes(), dtype="f4")
    try:
        with make_pass(ctx, size, shaders=lib, resolution=0.5) as plain:
            plain.run(d, proj, nt, linear_depth=True)
            v1 = plain.read().astype(np.float64)
        with make_pass(ctx, size, shaders=lib, resolution=0.5, multi_bounce=True, strength=2.0) as p:
            p.run(d, proj, nt, linear_depth=True, albedo=al)
            v = p.read().astype(np.float64)
            mb = np.frombuffer(p.multi_bounce.read(), np.float16).reshape(h, w, 4).astype(np.float64)
            assert p.multi_bounce.size == size
    finally:
        for obj in (d, nt, al):
            obj.release()
    assert np.isfinite(mb).all() and np.isfinite(v).all()
    assert np.abs(v - v1 ** 2).max() < 1e-5 and v1.min() < 0.9       # V^p of the same reduced V
    assert np.abs(mb[..., 3] - v).max() < 1e-3                         # w = V (half float)
    vv = v[..., None]
    a, b, c = 2.0404 * albedo - 0.3324, -4.7951 * albedo + 0.6417, 2.7552 * albedo + 0.6903
    assert np.abs(mb[..., :3] - np.maximum(vv, ((vv * a + b) * vv + c) * vv)).max() < 2e-3
    assert (mb[..., :3] >= vv - 1e-3).all() and mb.max() <= 1.0 + 1e-3


def test_accumulated_frames(ctx, lib):
    size = (40, 30)
    depth, normals, proj = demo(size)
    with make_pass(ctx, size, shaders=lib, resolution=0.5) as p:
        still = run_pass(p, depth, proj, normals)
        frames = [run_pass(p, depth, proj, normals, frame=k) for k in (1, 2, 3)]
        again = run_pass(p, depth, proj, normals)
    assert np.array_equal(still, again)
    for v in frames:
        assert v.shape == still.shape and np.isfinite(v).all() and v.min() >= 0.0 and v.max() <= 1.0
        assert np.abs(v - still).max() > 1e-4                  # the directions turned
    assert np.abs(frames[0] - frames[1]).max() > 1e-4
    assert np.abs(np.mean(frames, axis=0) - still).mean() < 0.02


@pytest.mark.parametrize("option", ["bent_normals", "specular_occlusion"])
@pytest.mark.parametrize("res", [0.5, 0.25])
def test_bent_normals_and_specular_occlusion_need_full_resolution(option, res):
    with pytest.raises(ValueError) as info:
        lsao_gl.Settings(resolution=res, **{option: True})
    message = str(info.value)
    assert "\n" not in message and "resolution" in message


# ---- update, memory, release ----------------------------------------------------------------

def test_update_equals_a_fresh_pass(ctx, lib):
    size = (40, 30)
    depth, normals, proj = demo(size)
    fresh = {}
    for key, settings in (("r2", dict(resolution=0.5, radius=2.0)), ("half", dict(resolution=0.5)),
                          ("full", dict(resolution=1.0)), ("quarter-r2", dict(resolution=0.25, radius=2.0))):
        fresh[key], _ = ao(ctx, lib, depth, proj, normals, **settings)
    with make_pass(ctx, size, shaders=lib, resolution=0.5) as p:
        assert np.array_equal(run_pass(p, depth, proj, normals), fresh["half"])
        visibility = p.visibility
        p.update(radius=2.0)
        assert p.reduced.inner.settings.radius == 2.0
        assert np.array_equal(run_pass(p, depth, proj, normals), fresh["r2"])
        p.update(resolution=0.25)
        assert np.array_equal(run_pass(p, depth, proj, normals), fresh["quarter-r2"])
        assert p.visibility is visibility
    with make_pass(ctx, size, shaders=lib, resolution=1.0) as p:
        assert np.array_equal(run_pass(p, depth, proj, normals), fresh["full"])
        p.update(resolution=0.5)
        assert p.reduced is not None
        assert np.array_equal(run_pass(p, depth, proj, normals), fresh["half"])
        p.update(resolution=1.0)
        assert p.reduced is None
        assert np.array_equal(run_pass(p, depth, proj, normals), fresh["full"])


def test_allocated_bytes_include_the_reduced_pass(ctx, lib):
    size = (40, 30)
    with make_pass(ctx, size, shaders=lib, resolution=0.5) as p:
        sizes = p.allocated_bytes()
        inner = p.reduced.inner
        lw, lh = inner.input_size
        assert sizes["reduced planes"] == 8 * lw * lh
        assert sizes["reduced normals"] == 16 * lw * lh
        assert sizes["reduced view_z"] == 4 * lw * lh
        assert sizes["reduced visibility"] == 4 * inner.size[0] * inner.size[1]
        # no full-resolution view z: the downsample and the upsample linearize the app's depth
        assert "view_z" not in sizes and sizes["visibility"] == 4 * 40 * 30
        assert {k[len("reduced "):] for k in sizes if k.startswith("reduced ")} >= set(inner.allocated_bytes())
    with make_pass(ctx, size, shaders=lib, resolution=0.5, estimator="paper") as p:
        assert "reduced normals" not in p.allocated_bytes()


def test_release_frees_everything(ctx):
    from test_lifetimes import live_gl_objects
    if glstate.gl_library() is None:
        pytest.skip("no GL library to count objects with")
    size = (40, 30)
    depth, normals, proj = demo(size)
    before = live_gl_objects()
    p = make_pass(ctx, size, resolution=0.5)          # its own shader library: programs too
    run_pass(p, depth, proj, None)                     # normals from depth: that buffer too
    p.update(radius=2.0)
    run_pass(p, depth, proj, normals)
    during = live_gl_objects()
    p.release()
    after = live_gl_objects()
    assert during["buffers"] > before["buffers"] and during["textures"] > before["textures"]
    assert after == before, (before, during, after)
    assert p.reduced.inner._released


def test_a_reduced_pass_runs_as_constructed(ctx, lib):
    depth, normals, proj = demo((24, 24))
    with LSAOPass(ctx, (24, 24), shaders=lib, resolution=0.5) as p:
        run_pass(p, depth, proj, normals)
