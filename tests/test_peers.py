"""The peers as shipped (XeGTAO, HBAO+), the slice march, the ray-traced hits and the GPU
timing command: analytic cases, each stage against a numpy twin, input errors, and the
report commands end to end at small sizes."""
import numpy as np
import pytest

from lsao_gl.bench.baselines import SliceMarchPass
from lsao_gl.bench.peers import XEGTAO_PRESETS, HBAOPlusPass, XeGTAOPass
from lsao_gl.projection import orthographic
from lsao_gl.testing import analytic


def _textures(ctx, frame):
    h, w = frame.depth.shape
    d = ctx.texture((w, h), 1, frame.depth.tobytes(), dtype="f4")
    n = ctx.texture((w, h), 3, np.ascontiguousarray(frame.normals, np.float32).tobytes(), dtype="f4")
    return d, n


def run(ctx, cls, frame, keep=None, **kw):
    """Visibility of ``cls`` on an analytic frame; ``keep(pass)`` reads intermediates."""
    d, n = _textures(ctx, frame)
    h, w = frame.depth.shape
    try:
        with cls(ctx, (w, h), **kw) as p:
            p.profile = True
            p.run(d, frame.projection, n, linear_depth=False)
            if keep is not None:
                keep(p)
            return p.read()
    finally:
        d.release()
        n.release()


def _read(texture, components=1, level=0):
    w, h = max(1, texture.size[0] >> level), max(1, texture.size[1] >> level)
    return np.frombuffer(texture.read(level=level), np.float32).reshape(h, w, components).squeeze(-1) \
        if components == 1 else np.frombuffer(texture.read(level=level), np.float32).reshape(h, w, components)


PEERS = [(XeGTAOPass, dict(quality=q)) for q in XEGTAO_PRESETS] + [(HBAOPlusPass, {}), (HBAOPlusPass, dict(steps=8)),
                                                                   (SliceMarchPass, dict(slices=8, steps=16))]
PEER_IDS = [f"xegtao-{q}" for q in XEGTAO_PRESETS] + ["hbao+", "hbao+8", "slice-march"]


@pytest.mark.parametrize("cls, kw", PEERS, ids=PEER_IDS)
@pytest.mark.parametrize("tilt", [0, 60])
def test_open_plane_is_unoccluded(ctx, cls, kw, tilt):
    v = run(ctx, cls, analytic.plane_frame((64, 64), tilt, fov=50.0), radius=1.0, **kw)[6:-6, 6:-6]
    if cls is not XeGTAOPass:
        assert v.min() >= 0.999          # measured 1.0
        return
    # XeGTAO's per-slice estimate is unbiased only over the slice angle: few slices leave
    # noise on an open plane (measured at tilt 60: low min 0.60 mean 0.960, medium 0.88 / 0.998,
    # high 0.95 / 0.999, ultra 0.97 / 0.999; facing: >= 0.906 / 0.995)
    assert v.mean() >= (0.95 if kw["quality"] == "low" else 0.995)
    assert v.min() >= {"low": 0.5, "medium": 0.85, "high": 0.94, "ultra": 0.96}[kw["quality"]]


@pytest.mark.parametrize("cls, kw", PEERS, ids=PEER_IDS)
def test_crease_darkens_toward_the_wall(ctx, cls, kw):
    case = analytic.crease_case(size=(96, 96))
    v = run(ctx, cls, case.frame, radius=0.5, **kw)
    near, far = case.floor & (case.distance < 0.2), case.floor & (case.distance > 1.2)
    assert v[near].mean() < v[far].mean() - 0.05 and np.isfinite(v).all()


def test_slice_march_converges_toward_the_crease(ctx):
    case = analytic.crease_case(size=(96, 96))
    errs = [np.abs(run(ctx, SliceMarchPass, case.frame, radius=0.5, slices=8, steps=s, max_distance=8.0) -
                   case.exact)[case.floor].mean() for s in (4, 16, 64)]
    assert errs[2] < errs[0] and errs[2] < 0.02, errs     # the same estimator as LSAO's default


def _mip_filter(d, effect_radius):
    """XeGTAO's weighted 2x2 depth filter (numpy twin of bench/xegtao_prefilter.comp)."""
    quads = np.stack([d[0::2, 0::2], d[0::2, 1::2], d[1::2, 0::2], d[1::2, 1::2]])
    far = quads.max(axis=0)
    r = 0.75 * effect_radius
    range_, start = 0.615 * r, r * (1 - 0.615)
    w = np.clip((far - quads) * (-1.0 / range_) + start / range_ + 1.0, 0.0, 1.0)
    return (w * quads).sum(axis=0) / w.sum(axis=0)


def test_xegtao_prefilter_matches_numpy(ctx):
    frame = analytic.demo_scene().render(analytic.default_camera((64, 48)), (64, 48))
    mips = []
    run(ctx, XeGTAOPass, frame, keep=lambda p: mips.extend(_read(p._mips, level=k) for k in range(5)), radius=0.4)
    depth = np.where(np.isnan(frame.view_z), 1e15, -frame.view_z)
    assert np.allclose(mips[0], depth, rtol=1e-5)
    level = depth
    for k in range(1, 5):
        level = _mip_filter(level, 0.4 * 1.457)
        sky = level > 1e14
        assert np.allclose(mips[k][~sky], level[~sky], rtol=1e-4) and (mips[k][sky] > 1e14).all(), k


def _unpack(e):
    bits = np.floor(e * 255.5).astype(int)
    return np.stack([(bits >> s) & 3 for s in (6, 4, 2, 0)], -1) / 3.0      # left, right, top, bottom


def _xegtao_denoise(term, edges):
    """numpy twin of bench/xegtao_denoise.comp (rows upward: top = row + 1)."""
    h, w = term.shape
    pad = lambda a: np.pad(a, [(1, 1), (1, 1)] + [(0, 0)] * (a.ndim - 2), mode="edge")
    t, e = pad(term), pad(_unpack(edges))
    at = lambda a, dx, dy: a[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
    el, er, et, eb = at(e, -1, 0), at(e, 1, 0), at(e, 0, 1), at(e, 0, -1)
    ec = at(e, 0, 0) * np.stack([el[..., 1], er[..., 0], et[..., 3], eb[..., 2]], -1)
    edginess = np.clip(4 - 2.5 - ec.sum(-1), 0, 1) / 1.5 * 0.5
    ec = np.clip(ec + edginess[..., None], 0, 1)
    dw = 0.425
    wtl = dw * (ec[..., 0] * el[..., 2] + ec[..., 2] * et[..., 0])
    wtr = dw * (ec[..., 2] * et[..., 1] + ec[..., 1] * er[..., 2])
    wbl = dw * (ec[..., 3] * eb[..., 0] + ec[..., 0] * el[..., 3])
    wbr = dw * (ec[..., 1] * er[..., 3] + ec[..., 3] * eb[..., 1])
    s = 1.2 * term + ec[..., 0] * at(t, -1, 0) + ec[..., 1] * at(t, 1, 0) + ec[..., 2] * at(t, 0, 1) \
        + ec[..., 3] * at(t, 0, -1) + wtl * at(t, -1, 1) + wtr * at(t, 1, 1) + wbl * at(t, -1, -1) + wbr * at(t, 1, -1)
    v = s / (1.2 + ec.sum(-1) + wtl + wtr + wbl + wbr) * 1.5
    return np.floor(np.clip(v, 0, 1) * 255 + 0.5) / 255


def test_xegtao_denoise_matches_numpy_and_keeps_edges(ctx):
    frame = analytic.demo_scene().render(analytic.default_camera((64, 48)), (64, 48))
    parts = {}
    v = run(ctx, XeGTAOPass, frame, keep=lambda p: parts.update(term=_read(p._term), edges=_read(p._edges)), radius=0.5)
    twin = _xegtao_denoise(parts["term"], parts["edges"])
    assert np.abs(v - twin).max() < 2.5 / 255          # one 8-bit step of rounding either side
    # the pillar's silhouette against the wall behind it carries no edge, and the sky none at all
    assert (_unpack(parts["edges"])[np.isnan(frame.view_z)] == 0).all()
    assert parts["term"].std() > 0.01 and v.std() < parts["term"].std() * 1.5


def _hbao_plus_blur(ao, depth, radius, sharpness=16.0, r_max=4):
    sigma = (r_max + 1) * 0.5
    out = ao
    for axis in (1, 0):
        total, weight = out.copy(), np.ones_like(out)
        for r in range(-r_max, r_max + 1):
            if r == 0:
                continue
            idx = np.clip(np.arange(out.shape[axis]) + r, 0, out.shape[axis] - 1)
            tap, tap_d = np.take(out, idx, axis=axis), np.take(depth, idx, axis=axis)
            with np.errstate(over="ignore", invalid="ignore"):
                dz = (tap_d - depth) * sharpness / radius
                w = np.nan_to_num(np.exp2(-r * r / (2 * sigma * sigma) - dz * dz))
            total += w * tap
            weight += w
        out = np.where(depth > 1e29, out, total / weight)
    return out


def test_hbao_plus_blur_matches_numpy(ctx):
    frame = analytic.demo_scene().render(analytic.default_camera((64, 48)), (64, 48))
    raw = {}
    v = run(ctx, HBAOPlusPass, frame, keep=lambda p: raw.update(ao=_read(p._ao, 2)), radius=0.5)
    twin = _hbao_plus_blur(raw["ao"][..., 0].astype(np.float64), raw["ao"][..., 1].astype(np.float64), 0.5)
    assert np.abs(v - twin).max() < 1e-4
    unblurred = run(ctx, HBAOPlusPass, frame, radius=0.5, blur=False)
    assert np.abs(unblurred - raw["ao"][..., 0]).max() == 0.0     # the blur is all that differs


@pytest.mark.parametrize("cls, kw, stages", [
    (XeGTAOPass, {}, {"prefilter", "main", "denoise"}),     # as shipped, the prefilter linearizes
    (HBAOPlusPass, {}, {"linearize", "ao", "blur_x", "blur_y"}),
    (HBAOPlusPass, dict(blur=False), {"linearize", "ao"})], ids=["xegtao", "hbao+", "hbao+ no blur"])
def test_every_stage_is_timed(ctx, demo_frame, cls, kw, stages):
    timings = {}
    run(ctx, cls, demo_frame, keep=lambda p: timings.update(p.timings), **kw)
    assert set(timings) == stages | {"total"} and abs(timings["total"] - sum(timings[s] for s in stages)) < 1e-9


@pytest.mark.parametrize("cls", [XeGTAOPass, HBAOPlusPass])
def test_peers_refuse_what_they_do_not_support(ctx, demo_frame, cls):
    d, n = _textures(ctx, demo_frame)
    h, w = demo_frame.depth.shape
    try:
        with cls(ctx, (w, h)) as p:
            with pytest.raises(ValueError, match="normals"):
                p.run(d, demo_frame.projection, linear_depth=False)
            with pytest.raises(ValueError, match="perspective"):
                p.run(d, orthographic(2.0, w / h, 0.1, 50.0), n, linear_depth=False)
    finally:
        d.release()
        n.release()
    with pytest.raises(ValueError, match="radius"):
        cls(ctx, (8, 8), radius=-1.0)


def test_bad_peer_settings_raise_before_gl(ctx):
    with pytest.raises(ValueError, match="quality"):
        XeGTAOPass(ctx, (8, 8), quality="max")
    with pytest.raises(ValueError, match="steps"):
        HBAOPlusPass(ctx, (8, 8), steps=6)
    with pytest.raises(ValueError, match="bias"):
        HBAOPlusPass(ctx, (8, 8), bias=1.0)


# ---- ray-traced hits -------------------------------------------------------------------------

def test_ray_hits_every_target():
    pytest.importorskip("embreex")
    from lsao_gl.bench.references import RayHits
    big = 50.0
    floor = np.array([[[-big, 0, -4], [big, 0, -4], [big, 0, big]], [[-big, 0, -4], [big, 0, big], [-big, 0, big]]])
    wall = np.array([[[-big, 0, -4], [big, 0, -4], [big, big, -4]], [[-big, 0, -4], [big, big, -4], [-big, big, -4]]])
    xs = np.array([0.05, 0.3, 0.6, 1.0])
    points = np.c_[np.zeros(4), np.zeros(4), -4 + xs]
    up = np.tile([0.0, 1.0, 0.0], (4, 1))
    open_floor = RayHits(floor, points, up, rays=64)
    assert all((open_floor.visibility(0.5, k) == 1.0).all() for k in ("inverse_square", "quadratic", "binary"))
    crease = RayHits(np.concatenate([floor, wall]), np.r_[points, [[np.nan] * 3]], np.r_[up, up[:1]], rays=4096)
    for kind in ("inverse_square", "quadratic"):
        for radius in (0.5, 2.0):     # one set of rays serves every radius
            v = crease.visibility(radius, kind)
            exact = 1.0 - analytic.crease_obscurance(xs, radius, falloff=kind)
            assert np.abs(v[:4] - exact).max() < 4e-3 and v[4] == 1.0, (kind, radius)
    binary = crease.visibility(0.5, "binary")
    assert binary[0] < binary[1] < binary[2] and binary[3] == 1.0     # the wall is out of reach from 1.0


# ---- the GPU timing command ------------------------------------------------------------------

def test_frame_timer_reads_each_query_a_frame_later(ctx):
    from lsao_gl.bench.gpu import FrameTimer
    timer = FrameTimer(ctx, kind="gpu")
    for i in range(3):
        timer.frame(lambda: ctx.finish())
        assert len(timer.times) == i       # frame i's query is read once frame i + 1 is submitted
    assert len(timer.close()) == 3 and all(t >= 0 for t in timer.times)


def test_bench_gpu_end_to_end(tmp_path, ctx):
    from lsao_gl import cli
    from lsao_gl.bench.gpu import RUNS
    out = tmp_path / "gpu.md"
    assert cli.main(["bench", "gpu", "--sizes", "48x32,64x36", "--frames", "2", "--out", str(out)]) == 0
    text = out.read_text()
    for size in ("48x32", "64x36"):
        rows = [line for line in text.splitlines() if line.startswith(f"| {size} |")]
        assert len(rows) == len(RUNS) and all(float(r.split("|")[3]) > 0 for r in rows)
    assert "LSAO high | " in text and "XeGTAO high" in text and "HBAO+ defaults" in text
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bench", "gpu", "--sizes", "64", "--out", str(out)])
    assert exit_.value.code == 2
