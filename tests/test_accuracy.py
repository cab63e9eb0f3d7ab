"""References, baselines and the accuracy harness (what accuracy costs in time)."""
import numpy as np
import pytest

import lsao_gl
from lsao_gl.testing import analytic
from lsao_gl.bench.frontier import frontier, time_to_reach
from lsao_gl.bench.baselines import GTAOPass, HBAOPass, RayMarchReference
from lsao_gl.projection import perspective
from lsao_gl.bench.references import raymarch_reference, raytraced_reference


def run(ctx, cls, frame, **kw):
    h, w = frame.depth.shape
    d = ctx.texture((w, h), 1, frame.depth.tobytes(), dtype="f4")
    n = ctx.texture((w, h), 3, np.ascontiguousarray(frame.normals).tobytes(), dtype="f4")
    try:
        with cls(ctx, (w, h), **kw) as p:
            p.run(d, frame.projection, n, linear_depth=False)
            return p.read()
    finally:
        d.release()
        n.release()


def _plane(tilt):
    return analytic.plane_frame((80, 80), tilt, fov=min(60.0, 1.6 * (90 - tilt)))


def _grazing_crease(size=(96, 96)):
    """Floor y = 0 meeting a wall x = 2 seen at a grazing angle: a wall point at height y has
    the exact obscurance of a floor point at distance y (symmetry)."""
    scene = analytic.AnalyticScene([analytic.Plane((0, 0, 0), (0, 1, 0)), analytic.Plane((2, 0, 0), (-1, 0, 0))])
    cam = analytic.Camera(analytic.look_at((0, 1.0, 3.0), (0.5, 0.6, -3.0)), perspective(60, 1, 0.05, 100))
    frame = scene.render(cam, size)
    ty, tx = np.mgrid[0:size[1], 0:size[0]]
    p = lsao_gl.Projection(frame.projection).view_position(tx, ty, np.nan_to_num(frame.view_z), size)
    inv = np.linalg.inv(cam.view)
    world = p @ inv[:3, :3].T + inv[:3, 3]
    wall = (frame.object_id == 1) & (world[..., 1] > 0.02) & (world[..., 1] < 1.0)
    return frame, wall, world[..., 1]


# ---- references -------------------------------------------------------------------------

@pytest.mark.parametrize("tilt", [0, 60, 85])
def test_screen_space_reference_plane(ctx, tilt):
    v = run(ctx, RayMarchReference, _plane(tilt), radius=1.0, azimuths=8, elevations=8, steps=48)
    assert v.min() >= 0.999


def test_screen_space_reference_crease(ctx):
    frame, wall, height = _grazing_crease()
    v = run(ctx, RayMarchReference, frame, radius=0.5, azimuths=16, elevations=16, steps=96)
    exact = 1.0 - analytic.crease_obscurance(height[wall], 0.5, n=256)
    assert np.abs(v[wall] - exact).mean() < 0.01     # measured 0.0055


def test_gpu_and_numpy_screen_space_references_agree(ctx):
    size = (40, 30)
    frame = analytic.demo_scene().render(analytic.default_camera(size), size)
    gpu = run(ctx, RayMarchReference, frame, radius=0.5, azimuths=6, elevations=6, steps=40)
    ref = raymarch_reference(frame.view_z, frame.normals, frame.projection, 0.5, azimuths=6, elevations=6, steps=40)
    diff = np.abs(gpu - ref)
    assert diff.mean() < 1e-3 and np.percentile(diff, 99) < 0.03   # same rays: only float32 hit flips differ
    assert ref.min() < 0.8


def test_ray_traced_reference_plane_and_crease():
    pytest.importorskip("embreex")
    big = 50.0
    floor = np.array([[[-big, 0, -4], [big, 0, -4], [big, 0, big]], [[-big, 0, -4], [big, 0, big], [-big, 0, big]]])
    wall = np.array([[[-big, 0, -4], [big, 0, -4], [big, big, -4]], [[-big, 0, -4], [big, big, -4], [-big, big, -4]]])
    xs = np.array([0.02, 0.1, 0.3, 0.6, 1.0, 1.5])
    points = np.c_[np.zeros(6), np.zeros(6), -4 + xs]
    up = np.tile([0.0, 1.0, 0.0], (6, 1))
    assert (raytraced_reference(floor, points, up, 0.5, rays=256) == 1.0).all()
    v = raytraced_reference(np.concatenate([floor, wall]), points, up, 0.5, rays=4096)
    assert np.abs(v - (1.0 - analytic.crease_obscurance(xs, 0.5))).max() < 3e-3   # measured 1e-3
    sky = raytraced_reference(floor, np.full((2, 3), np.nan), up[:2], 0.5, rays=16)
    assert (sky == 1.0).all()


# ---- baselines: the same plane / crease / sky tests as LSAO --------------------------------

BASELINES = [(HBAOPass, dict(directions=16, steps=16)), (GTAOPass, dict(slices=16, steps=8))]


@pytest.mark.parametrize("cls, kw", BASELINES, ids=["hbao", "gtao"])
@pytest.mark.parametrize("tilt", [0, 30, 60, 85])
def test_baseline_plane(ctx, cls, kw, tilt):
    v = run(ctx, cls, _plane(tilt), radius=1.0, **kw)
    assert v[8:-8, 8:-8].min() >= 0.99


@pytest.mark.parametrize("cls, kw, bound", [(HBAOPass, dict(directions=16, steps=16), 0.02),
                                            (GTAOPass, dict(slices=8, steps=16), 0.06)], ids=["hbao", "gtao"])
def test_baseline_crease(ctx, cls, kw, bound):
    frame, distance, exact, floor = analytic.crease_case()
    v = run(ctx, cls, frame, radius=0.5, **kw)
    # measured: HBAO 0.006, GTAO 0.046 (its falloff blends horizons, an estimator of its own)
    assert np.abs(v - exact)[floor].mean() < bound
    bins = np.digitize(distance[floor], np.linspace(0.01, 1.5, 16))
    means = [v[floor][bins == i].mean() for i in range(1, 16)]
    assert all(a <= b + 2e-3 for a, b in zip(means, means[1:]))


@pytest.mark.parametrize("cls, kw", BASELINES + [(RayMarchReference, dict(azimuths=4, elevations=4, steps=16))],
                         ids=["hbao", "gtao", "reference"])
def test_baseline_sky_and_nan(ctx, demo_frame, cls, kw):
    frame = demo_frame
    depth = frame.depth.copy()
    depth[:, :20] = np.nan
    depth[5:9] = 1.0
    v = run(ctx, cls, analytic.Frame(depth, frame.view_z, frame.normals, frame.object_id, frame.projection), **kw)
    assert np.isfinite(v).all() and (v[:, :20] == 1.0).all() and (v[5:9] == 1.0).all() and v.min() < 0.95


def test_baselines_need_normals(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    d = ctx.texture((w, h), 1, demo_frame.depth.tobytes(), dtype="f4")
    with HBAOPass(ctx, (w, h)) as p, pytest.raises(ValueError, match="normals"):
        p.run(d, demo_frame.projection, linear_depth=False)
    d.release()
    with pytest.raises(ValueError, match="directions"):
        HBAOPass(ctx, (8, 8), directions=0)


# ---- the harness ---------------------------------------------------------------------------

def test_lsao_error_falls_as_k_grows(ctx):
    size = (96, 64)
    frame = analytic.demo_scene().render(analytic.default_camera(size), size)
    ref = run(ctx, RayMarchReference, frame, radius=0.5, azimuths=16, elevations=8, steps=64)
    errs = [np.abs(lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, radius=0.5,
                                              directions=k, resolution=1.0, ctx=ctx) - ref).mean()
            for k in (4, 8, 16, 32)]
    assert all(a >= b - 5e-4 for a, b in zip(errs, errs[1:])), errs
    assert errs[-1] < errs[0]


def test_frontier_and_interpolation():
    pts = [(1.0, 0.2), (2.0, 0.1), (3.0, 0.15), (4.0, 0.05)]
    assert frontier(pts) == [(1.0, 0.2), (2.0, 0.1), (4.0, 0.05)]
    t = time_to_reach(pts, (0.1 * 0.05) ** 0.5)
    assert 2.0 < t < 4.0 and abs(t - 2.0 ** 1.5) < 1e-6       # geometric midpoint in log-log
    assert time_to_reach(pts, 0.01) is None and time_to_reach(pts, 0.5) == 1.0


def test_round_ratios_and_dominance():
    from lsao_gl.bench.flow import dominated_by, round_ratios
    # a slow stretch of the machine (round 3) slows both methods: each round's own ratio is 0.8
    ours, theirs = [8.0, 8.0, 16.0, 8.0], [10.0, 10.0, 20.0, 10.0]
    assert round_ratios(ours, theirs) == (0.8, 0.8, 0.8)
    ratio, low, high = round_ratios([9.0, 11.0, 10.0, 12.0, 8.0], [10.0] * 5)
    assert (ratio, low, high) == (1.0, 0.9, 1.1)
    assert round_ratios([5.0], [10.0]) == (0.5, 0.5, 0.5)
    rounds = {"LSAO fast": ours, "LSAO slow": [12.0, 9.0, 24.0, 12.0], "peer": theirs}
    points = [("LSAO fast", 8.0, 0.01), ("LSAO slow", 12.0, 0.01), ("peer", 10.0, 0.05)]
    # per round the slow preset takes 1.2x, 0.9x, 1.2x, 1.2x the peer's time: not as fast
    assert dominated_by("peer", 0.05, points, rounds) == "fast (0.80)"
    assert dominated_by("peer", 0.005, points, rounds) == "none"     # a lower error than every preset
    assert dominated_by("LSAO fast", 0.01, points, rounds) == ""


def test_per_pixel_stages_compare_round_by_round():
    from lsao_gl.bench.flow import per_pixel_rows
    entries = [("LSAO medium", None, {}), ("XeGTAO high", None, {}), ("HBAO+ defaults", None, {})]
    # round 2 runs 2x slower for everything: per round gather + reconstruction is 1.2x the denoise
    ours = [dict(downsample=4.0, gather=4.0, reconstruct=2.0, upsample=10.0),
            dict(downsample=8.0, gather=8.0, reconstruct=4.0, upsample=20.0),
            dict(downsample=4.0, gather=4.0, reconstruct=2.0, upsample=10.0)]
    xe = [dict(prefilter=8.0, main=50.0, denoise=5.0), dict(prefilter=16.0, main=100.0, denoise=10.0),
          dict(prefilter=8.0, main=50.0, denoise=5.0)]
    times = [(0, {}, 0, [20.0, 40.0, 20.0], ours), (0, {}, 0, [63.0, 126.0, 63.0], xe), (0, {}, 0, [1.0] * 3, [{}] * 3)]
    rows = per_pixel_rows([("yard", entries, times, None)])
    assert rows == [["yard", "LSAO medium", "6.0", "1.20 (1.20 to 1.20)", "10.0", "2.00 (2.00 to 2.00)",
                     "4.0", "0.50 (0.50 to 0.50)"]]


def test_budget_comparison():
    from lsao_gl.bench.frontier import best_within, budgets_lost
    ours = [(1.0, 0.2), (2.0, 0.1), (4.0, 0.05)]
    theirs = [(0.5, 0.3), (1.5, 0.15), (3.0, 0.08)]
    assert best_within(ours, 0.9) is None and best_within(ours, 2.5) == 0.1
    # shared budgets start at 1.0: at 1.5 ours (0.2) is worse than theirs (0.15); at 3.0 too
    assert budgets_lost(ours, theirs) == [(1.5, 0.2, 0.15), (3.0, 0.1, 0.08)]
    assert budgets_lost([(1.0, 0.1), (3.0, 0.05)], theirs) == []


def test_accuracy_report_quick(tmp_path, ctx):
    from lsao_gl import cli
    out = tmp_path / "accuracy.md"
    saved = tmp_path / "data.pkl"
    assert cli.main(["bench", "accuracy", "--quick", "--repeats", "1", "--out", str(out), "--save-data", str(saved)]) == 0
    text = out.read_text()
    again = tmp_path / "again.md"       # formatting alone, from the saved measurements
    assert cli.main(["bench", "accuracy", "--out", str(again), "--load-data", str(saved)]) == 0
    assert again.read_text() == text
    assert "Headline" in text and "courtyard" in text and (tmp_path / "images" / "accuracy_courtyard.png").exists()
    for section in ("At equal ray-traced error", "Where LSAO loses", "Converged error and bias", "noise floor",
                    "XeGTAO against its own target", "same-estimator pairs", "| courtyard | XeGTAO high |"):
        assert section in text, section
    assert text.count("## Headline") == 2          # one per falloff


def _fake_scene():
    """Measurements made up so that the answers are known."""
    from lsao_gl.bench.measurements import Result, SceneData
    from lsao_gl.bench.methods import HBAO_PLUS, LSAO, XEGTAO

    def result(method, settings, ms, mae, falloff=None):
        r = Result(method, settings, falloff, ms, np.zeros((2, 2)))
        for f in ("inverse_square", "quadratic"):
            r.scores[("rt", f)] = r.scores[("ss", f)] = {"mae": mae, "signed": mae, "rmse": mae, "p99": mae}
        return r
    results = [result(LSAO, dict(preset="low"), 10.0, 0.04, f) for f in ("inverse_square", "quadratic")]
    results += [result(LSAO, dict(preset="medium"), 40.0, 0.02, f) for f in ("inverse_square", "quadratic")]
    results += [result(XEGTAO, dict(quality="high"), 5.0, 0.03), result(XEGTAO, dict(quality="ultra"), 8.0, 0.01),
                result(HBAO_PLUS, dict(), 4.0, 0.08), result(HBAO_PLUS, dict(steps=8), 6.0, 0.01)]   # a tie
    return SceneData("fake", 2, np.ones((2, 2), bool), results, {}, {})


def test_equal_error_and_losses_read_the_measurements():
    from lsao_gl.bench import accuracy_tables as tables
    scene = _fake_scene()
    text = "\n".join(tables.equal_error([scene], "inverse_square"))
    # XeGTAO high (0.03) lies between LSAO low (0.04, 10 ms) and medium (0.02, 40 ms, the default): in log-log,
    # 10 * 4 ** (ln 0.75 / ln 0.5) = 17.8 ms
    assert "| fake | XeGTAO high | 0.0300 | 5.0 | 17.8 ms | 3.56x |" in text
    assert "| fake | XeGTAO ultra | 0.0100 | 8.0 | not reached: converges to 0.0200 | - |" in text
    assert "| fake | HBAO+ defaults | 0.0800 | 4.0 | <= 10.0 ms (its cheapest) | <= 2.50x |" in text
    losses = "\n".join(tables.where_lsao_loses([scene], []))
    assert "XeGTAO ultra 0.0100" in losses and "HBAO+ steps=8 0.0100" in losses and "HBAO+ defaults 0.0800" not in losses
    assert "takes longer than XeGTAO high on 1 of 1 scenes (8.0x" in losses
