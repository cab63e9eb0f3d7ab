"""What a user sees: no structured artifacts at the default settings. Star spokes around
objects, obscurance leaking across depth discontinuities, open planes darkening next to the
sky or a clipped region, black back faces: each has a metric that sees it here."""
import dataclasses

import numpy as np
import pytest
import trimesh

import lsao_gl
from lsao_gl.lsao_pass import LSAOPass
from lsao_gl.projection import Projection, look_at, orthographic, perspective
from lsao_gl.testing import analytic
from lsao_gl.testing.spokes import sphere_on_floor, spoke_amplitude
from lsao_gl.testing.streaks import PITCHES, sphere_on_floor_at_pitch, streak_residual

# The floors every preset keeps (issue 25; docs/spokes.md measures them): top-down spokes and
# grazing streaks at every pitch, and the default's tighter streak floor (it measured 0.0023).
SPOKE_LIMIT = 0.005
PRESET_STREAK_LIMIT = 0.0030
STREAK_BOUND = 0.0025


@pytest.fixture(scope="module")
def spoke_scene():
    return sphere_on_floor()


def _spokes(ctx, scene, **settings):
    f = scene.frame
    v = lsao_gl.ambient_obscurance(f.depth, f.projection, normals=f.normals, ctx=ctx, **settings)
    return spoke_amplitude(v, scene, lsao_gl.Settings(**settings).directions)


@pytest.mark.parametrize("settings", [{}, dict(directions=8), dict(directions=16)],
                         ids=["defaults", "K=8", "K=16"])
def test_no_star_spokes(ctx, spoke_scene, settings):
    spokes = _spokes(ctx, spoke_scene, **settings)
    assert spokes.obscurance > 0.05     # the rings are occluded: there is something to modulate
    assert spokes.amplitude <= SPOKE_LIMIT


def test_one_direction_set_shows_the_spokes(ctx, spoke_scene):
    """The metric sees what interleaving removes: one set of K = 8 directions."""
    assert _spokes(ctx, spoke_scene, directions=8, interleave=1).amplitude > 3 * SPOKE_LIMIT


def test_static_mode_is_deterministic_and_frames_turn_the_directions(ctx, spoke_scene):
    f = spoke_scene.frame
    size = f.depth.shape[::-1]
    depth = ctx.texture(size, 1, f.depth.tobytes(), dtype="f4")
    try:
        with LSAOPass(ctx, size, directions=8) as p:
            runs = {}
            for key, frame in (("static", None), ("f1", 1), ("again", None), ("f2", 2)):
                p.run(depth, f.projection, linear_depth=False, frame=frame)
                runs[key] = p.read()
            with pytest.raises(TypeError):
                p.run(depth, f.projection, linear_depth=False, frame=1.5)
    finally:
        depth.release()
    assert np.array_equal(runs["static"], runs["again"])
    assert not np.array_equal(runs["f1"], runs["f2"]) and not np.array_equal(runs["f1"], runs["static"])
    # A turned frame is the same image up to the residual angular noise.
    assert np.abs(runs["f1"] - runs["static"]).mean() < 0.01


def test_no_leak_across_a_depth_discontinuity(ctx):
    """A sphere 25 units in front of a wall: the wall beyond two pixels of its silhouette keeps
    its own visibility (1: nothing within reach), so the reconstruction merged nothing across."""
    size = (96, 72)
    scene = analytic.AnalyticScene([analytic.Plane((0, 0, -30), (0, 0, 1)), analytic.Sphere((0.3, 0, -5), 1.0)])
    frame = scene.render(analytic.Camera(np.eye(4), perspective(40, size[0] / size[1], 0.1, 100)), size)
    sphere = frame.object_id == 1
    ys, xs = np.nonzero(sphere)
    ty, tx = np.mgrid[0:size[1], 0:size[0]]
    dist = np.min(np.hypot(tx[..., None] - xs, ty[..., None] - ys), axis=-1)
    wall = (frame.object_id == 0) & (dist > 2)
    for normals in (frame.normals, None):
        v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=normals, ctx=ctx)
        assert v[wall].min() >= 0.999


# ---- open planes next to the sky, the horizon and clipped regions ------------------------------

ESTIMATORS = ["cosine", "horizon"]


def _floor(size, height, pitch_deg, projection):
    target = (0.0, height + np.tan(np.radians(pitch_deg)) * 10.0, -10.0)
    camera = analytic.Camera(look_at((0.0, height, 0.0), target), projection)
    return analytic.AnalyticScene([analytic.Plane((0, 0, 0), (0, 1, 0))]).render(camera, size)


def _assert_open(ctx, frame, mask, estimator, linear=False, bound=0.99):
    depth = frame.depth
    if linear:
        depth = np.where(np.isnan(frame.view_z), np.inf, -frame.view_z).astype(np.float32)
    for normals in (frame.normals, None):      # given, and reconstructed from depth
        v = lsao_gl.ambient_obscurance(depth, frame.projection, normals=normals, estimator=estimator,
                                       linear_depth=linear, ctx=ctx)
        assert mask.sum() > 100
        assert v[mask].min() >= bound, (estimator, normals is None, float(v[mask].min()))


# Window depth in float32 resolves a far floor only with reversed Z beyond ratios of ~1e3
# (as tests/test_stability.py's near/far cases); linear view depth at any ratio.
DEPTHS = [(0.1, 100.0, False, False), (0.01, 1.0e4, True, False), (0.01, 1.0e4, False, True),
          (0.05, None, True, False)]


@pytest.mark.parametrize("estimator", ESTIMATORS)
@pytest.mark.parametrize("height", [0.02, 0.3, 3.0])
@pytest.mark.parametrize("near, far, reversed_z, linear", DEPTHS,
                         ids=["near-far 1e3", "near-far 1e6 reversed Z", "near-far 1e6 linear depth",
                              "infinite far reversed Z"])
def test_floor_up_to_the_horizon(ctx, estimator, height, near, far, reversed_z, linear):
    """A camera above an unbounded floor looking slightly down: the floor recedes to a horizon
    in view, with sky above it."""
    size = (128, 96)
    frame = _floor(size, height, -5.0, perspective(60, size[0] / size[1], near, far, reversed_z=reversed_z))
    floor = frame.object_id == 0
    assert (~floor).sum() > 1000          # sky in view: the floor's last rows meet it
    _assert_open(ctx, frame, floor, estimator, linear)


@pytest.mark.parametrize("estimator", ESTIMATORS)
@pytest.mark.parametrize("ortho", [False, True], ids=["perspective", "orthographic"])
def test_slab_top_against_the_sky(ctx, estimator, ortho):
    """A slab's top face ends in view with sky beyond (its rim, as a wall's top)."""
    size = (128, 96)
    proj = orthographic(3.0, size[0] / size[1], 0.1, 50) if ortho else perspective(60, size[0] / size[1], 0.1, 100)
    camera = analytic.Camera(look_at((0.0, 2.0, 4.0), (0.0, 0.0, -2.0)), proj)
    frame = analytic.AnalyticScene([analytic.Box((-20, -0.2, -6), (20, 0.0, 10))]).render(camera, size)
    top = frame.object_id == 0
    assert top.any(axis=1).sum() < size[1] - 10      # the rim is in view
    _assert_open(ctx, frame, top, estimator)


@pytest.mark.parametrize("estimator", ESTIMATORS)
@pytest.mark.parametrize("near", [4.0, 6.0])
def test_orthographic_floor_clipped_by_the_near_plane(ctx, estimator, near):
    size = (128, 96)
    frame = _floor(size, 3.0, -30.0, orthographic(2.0, size[0] / size[1], near, 50.0))
    floor = frame.object_id == 0
    assert 10 < (~floor).any(axis=1).sum() < size[1]     # part of the view is clipped away
    _assert_open(ctx, frame, floor, estimator)


# ---- back faces ---------------------------------------------------------------------------

def test_back_faces_seen_through_holes_are_not_black(ctx):
    """A sphere mesh with a hole facing the camera: through it the G-buffer sees the inside of
    the far side (back faces). Their side is hidden from the depth buffer: not black."""
    from lsao_gl.render.gbuffer import GBuffer, SceneBuffers
    from lsao_gl.render.mesh import Scene

    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    keep = sphere.triangles_center[:, 2] < 0.75               # a hole of ~40 degrees toward +z
    holed = (sphere.vertices, sphere.faces[keep], None, None)
    floor = trimesh.creation.box(extents=(8, 0.1, 8), transform=_translate(0, -1.05, 0))
    scene = Scene.from_meshes([holed, (floor.vertices, floor.faces, None, None)])
    size = (96, 96)
    view = look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0))
    proj = perspective(40, 1.0, 0.5, 20.0)
    gb = GBuffer(ctx, size)
    buffers = SceneBuffers(ctx, scene)
    try:
        gb.render(buffers, view, proj, albedo=False)
        lin = np.frombuffer(gb.view_depth.read(), np.float32).reshape(size[1], size[0])
        with LSAOPass(ctx, size, radius=0.5) as p:
            p.run(gb.view_depth, proj, gb.normals, linear_depth=True)
            v = p.read()
    finally:
        buffers.release()
        gb.release()
    exact = analytic.AnalyticScene([analytic.Sphere((0, 0, 0), 1.0)]).render(analytic.Camera(view, proj), size)
    through = (exact.object_id == 0) & (lin > -exact.view_z + 0.5)     # deeper than the front surface
    assert through.sum() > 30
    assert np.median(v[through]) > 0.9 and v[through].min() > 0.5


def _translate(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def test_courtyard_arches_are_closed_surfaces():
    """Each arch is one closed ring: no end faces of separate segments at the seams."""
    from lsao_gl.render.courtyard import _arch
    vertices, faces = _arch(0.9, 1.2, 0.5, segments=10)
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0                                   # faces point outward
    radii = np.hypot(vertices[:, 0], vertices[:, 1])
    assert np.allclose(np.sort(np.unique(np.round(radii, 9))), [0.9, 1.2])


# ---- dark specks on faces one pixel wide -----------------------------------------------------

@pytest.fixture(scope="module")
def top_down(ctx):
    """The courtyard from above (bench.spokes_report.top_down_camera) at the CLI's default size,
    where the fountain's rim and the steps' risers show as faces one pixel wide: (V of
    ``**settings``, a function), the output's view depth and the ray-traced truth."""
    from lsao_gl.bench.harness import Harness
    from lsao_gl.bench.references import RayHits
    from lsao_gl.bench.spokes_report import top_down_camera
    from lsao_gl.render import courtyard

    yard = courtyard()
    size, guard = (960, 540), 54          # the CLI's default size and guard band: specks are single pixels
    harness = Harness(ctx, size, guard, 1)
    frame = harness.frame(yard, top_down_camera(yard))
    w, h = size
    depth = np.frombuffer(frame.depth.read(), np.float32).reshape(h + 2 * guard, w + 2 * guard)
    depth = depth[guard:guard + h, guard:guard + w]
    truth = RayHits(frame.triangles, frame.world_p, frame.world_n, rays=128, seed=0).visibility(
        frame.radius, "inverse_square").reshape(h, w)

    def run(**settings):
        return harness.visibility(LSAOPass, frame, radius=yard.default_radius, **settings)
    yield run, depth, truth
    frame.release()
    harness.release()


def test_the_sets_add_no_dark_specks_top_down(top_down):
    """Judged against the ray-traced truth (which has dark one-pixel faces of its own), the
    interleaved sets at full resolution add no more isolated too-dark pixels than one set of
    K = 16 (measured: 2 and 3)."""
    from lsao_gl.testing.specks import dark_specks, error_specks

    run, depth, truth = top_down
    sets = run(resolution=1.0)
    one_set = run(resolution=1.0, directions=16, interleave=1)
    assert dark_specks(truth, depth, margin=0.2).sum() > 10      # the truth's own one-pixel dark faces
    too_dark = error_specks(sets, truth, depth)[0]
    assert too_dark.sum() <= error_specks(one_set, truth, depth)[0].sum(), list(zip(*np.nonzero(too_dark)))


@pytest.mark.xfail(strict=True, reason="known defect: at half resolution one pixel of a side face one "
                   "pixel wide at a diagonal silhouette (960x540 top-down, row 328) is too dark (V 0.66 against "
                   "the truth's 0.84; full resolution 0.70, just inside the speck margin): 2 too-dark specks "
                   "against full resolution's 1. The stairs' dotted risers (5) are gone: the downsample keeps a "
                   "far-side texel only where the block centre's ray meets its plane")
def test_the_reduced_default_adds_no_dark_specks_top_down(top_down):
    """The default (half resolution) adds no more isolated too-dark pixels than full resolution."""
    from lsao_gl.testing.specks import error_specks

    run, depth, truth = top_down
    too_dark = error_specks(run(), truth, depth)[0]
    assert too_dark.sum() <= error_specks(run(resolution=1.0), truth, depth)[0].sum(), list(zip(*np.nonzero(too_dark)))


def test_the_speck_metric_sees_a_dot_and_not_a_crease():
    from lsao_gl.testing.specks import dark_specks
    v = np.full((16, 16), 0.9)
    v[:, 8] = 0.4                       # a dark line one pixel wide (a crease seen from above)
    v[4, 3] = 0.3                       # a single dark pixel
    depth = np.full((16, 16), 5.0)
    depth[4, 4] = 9.0                   # beside the dot: another surface, not judged with it
    assert dark_specks(v, depth).sum() == 1 and dark_specks(v, depth)[4, 3]
    v[10, 12] = 0.3
    depth[10, 12] = 50.0                # a dark pixel on a surface of its own (a pillar's top)
    assert not dark_specks(v, depth)[10, 12]


@pytest.fixture(scope="module")
def streak_scenes():
    return [sphere_on_floor_at_pitch(p) for p in PITCHES]


def _streaks(ctx, scene, **settings):
    f = scene.frame
    v = lsao_gl.ambient_obscurance(f.depth, f.projection, normals=f.normals, radius=scene.radius, ctx=ctx, **settings)
    return streak_residual(v, scene)


def test_streak_metric_is_blind_to_what_depends_on_the_distance_alone(streak_scenes):
    """Any V that is a function of the floor distance from the contact point (the true
    obscurance is one) has no streaks: the arcs are where the metric thinks they are."""
    for scene in streak_scenes:
        f = scene.frame
        h, w = f.depth.shape
        ty, tx = np.mgrid[0:h, 0:w]
        p = Projection(f.projection).view_position(tx, ty, np.nan_to_num(f.view_z, nan=-1.0), (w, h))
        world = (p.reshape(-1, 3) - scene.view[:3, 3]) @ scene.view[:3, :3]
        rho = np.hypot(world[:, 0], world[:, 2]).reshape(h, w)
        v = 1.0 - 0.3 * np.exp(-rho / scene.sphere_radius)
        streaks = streak_residual(v, scene)
        assert streaks.samples > 1000
        assert streaks.residual < 2e-4


def test_one_direction_set_shows_grazing_streaks(ctx, streak_scenes):
    """The metric sees the fans of one set of K = 16 directions (about twice the default's)."""
    for scene in streak_scenes:
        one_set = _streaks(ctx, scene, directions=16, interleave=1).residual
        assert one_set > 1.6 * _streaks(ctx, scene).residual
        assert one_set > 2 * _streaks(ctx, scene, directions=16, interleave=2).residual


@pytest.mark.parametrize("pitch_index", range(len(PITCHES)), ids=[f"pitch {p:g}" for p in PITCHES])
def test_grazing_streaks_within_the_defaults_floor(ctx, streak_scenes, pitch_index):
    assert _streaks(ctx, streak_scenes[pitch_index]).residual <= STREAK_BOUND


@pytest.mark.parametrize("name", list(lsao_gl.PRESETS))
def test_every_preset_keeps_the_artifact_floors(ctx, spoke_scene, streak_scenes, name):
    settings = dataclasses.asdict(lsao_gl.Settings.preset(name))
    assert _spokes(ctx, spoke_scene, **settings).amplitude <= SPOKE_LIMIT
    del settings["radius"]         # each streak scene's own
    for scene in streak_scenes:
        assert _streaks(ctx, scene, **settings).residual <= PRESET_STREAK_LIMIT


def test_the_papers_algorithm_is_a_reference_not_a_preset(ctx, spoke_scene):
    """Its one set of K = 16 directions is what the floors keep out of the presets."""
    assert "paper" not in lsao_gl.PRESETS
    with pytest.raises(ValueError, match="not a preset"):
        lsao_gl.Settings.preset("paper")
    assert _spokes(ctx, spoke_scene, **lsao_gl.PAPER_ALGORITHM).amplitude > SPOKE_LIMIT
