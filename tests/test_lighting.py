"""What lighting needs besides V: the thickness prior, bent normals, multi-bounce and specular
occlusion; each compiled out and allocated only when asked."""
import dataclasses

import numpy as np
import pytest

import lsao_gl
from lsao_gl.lsao_pass import LSAOPass
from lsao_gl.testing import analytic, numpy_twin

# the full-resolution sweep itself (conftest.FULL_RESOLUTION)
pytestmark = pytest.mark.usefixtures("full_resolution_defaults")

OPTIONS = dict(bent_normals=True, multi_bounce=True, specular_occlusion=True)


def _textures(ctx, frame, normals=True):
    h, w = frame.depth.shape
    depth = ctx.texture((w, h), 1, frame.depth.astype(np.float32).tobytes(), dtype="f4")
    nrm = ctx.texture((w, h), 3, frame.normals.astype(np.float32).tobytes(), dtype="f4") if normals else None
    return depth, nrm


def _run(ctx, frame, normals=True, albedo=None, roughness=None, **settings):
    """(V, bent normals or None, multi-bounce or None, specular occlusion or None) as arrays."""
    h, w = frame.depth.shape
    depth, nrm = _textures(ctx, frame, normals)
    albedo_tex = None
    if albedo is not None:
        albedo_tex = ctx.texture((w, h), 3, np.broadcast_to(np.asarray(albedo, np.float32), (h, w, 3)).copy().tobytes(),
                                 dtype="f4")
    try:
        with LSAOPass(ctx, (w, h), **settings) as ao:
            ao.run(depth, frame.projection, nrm, linear_depth=False, albedo=albedo_tex, roughness=roughness)
            out = [ao.read()]
            for tex, channels in ((ao.bent_normals, 4), (ao.multi_bounce, 4), (ao.specular_occlusion, 1)):
                out.append(None if tex is None else
                           np.frombuffer(tex.read(), np.float16).reshape(h, w, channels).astype(np.float64))
            return out
    finally:
        for tex in (depth, nrm, albedo_tex):
            if tex is not None:
                tex.release()


def _unit(b):
    return b[..., :3] / np.linalg.norm(b[..., :3], axis=-1, keepdims=True)


def _angle(a, b):
    return np.degrees(np.arccos(np.clip(np.sum(a * b, -1), -1.0, 1.0)))


@pytest.fixture(scope="module")
def board_frame():
    size = (72, 56)
    return analytic.thin_board_scene().render(analytic.default_camera(size), size)


# ---- the default run is untouched -----------------------------------------------------------

def test_defaults_ask_for_nothing():
    s = lsao_gl.Settings()
    assert not s.has_thickness and not s.computes_bent_normals and not s.multi_bounce
    assert lsao_gl.lsao_pass.shader_variant(s)["BENT_NORMALS"] == 0


def test_default_run_allocates_and_dispatches_nothing_new(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth, nrm = _textures(ctx, demo_frame)
    with LSAOPass(ctx, (w, h)) as plain, LSAOPass(ctx, (w, h), **OPTIONS) as full:
        assert plain.bent_normals is None and plain.multi_bounce is None and plain.specular_occlusion is None
        assert plain._records.size * 2 == full._records.size       # (occlusion, measure) only
        assert lsao_gl.lsao_pass.sweep_variant(plain.settings, 1, plain.segments)["THICKNESS"] == 0
        plain.run(depth, demo_frame.projection, nrm, linear_depth=False)
        assert "lighting" not in plain.dispatches
    depth.release()
    nrm.release()


@pytest.mark.parametrize("options", [dict(bent_normals=True), OPTIONS], ids=["bent normals", "all outputs"])
def test_visibility_is_bit_identical_with_the_outputs_on(ctx, demo_frame, options):
    plain = _run(ctx, demo_frame)[0]
    extra = dict(albedo=(0.5, 0.4, 0.3), roughness=0.5) if options.get("multi_bounce") else {}
    v = _run(ctx, demo_frame, **options, **extra)[0]
    assert np.array_equal(plain.view(np.uint32), v.view(np.uint32))


def test_infinite_thickness_is_the_default_bit_for_bit_and_a_huge_one_too(ctx, board_frame):
    plain = _run(ctx, board_frame)[0]
    assert np.array_equal(plain, _run(ctx, board_frame, thickness=float("inf"))[0])
    # a finite thickness compiles the prior in; deeper than any step, it breaks no link
    assert np.array_equal(plain, _run(ctx, board_frame, thickness=1e9)[0])


# ---- thickness ------------------------------------------------------------------------------

def test_update_of_the_thickness_equals_a_fresh_pass(ctx, board_frame):
    h, w = board_frame.depth.shape
    depth, nrm = _textures(ctx, board_frame)
    try:
        with LSAOPass(ctx, (w, h), thickness=1.0) as ao:
            ao.run(depth, board_frame.projection, nrm, linear_depth=False)
            ao.update(thickness=0.2)          # a per-run value: no reallocation, the block rewritten
            ao.run(depth, board_frame.projection, nrm, linear_depth=False)
            updated = ao.read()
    finally:
        depth.release()
        nrm.release()
    assert np.array_equal(updated, _run(ctx, board_frame, thickness=0.2)[0])
    assert not np.array_equal(updated, _run(ctx, board_frame, thickness=1.0)[0])


THICK_CASES = [dict(thickness=0.2), dict(thickness=0.05, thickness_mode="relative"), dict(thickness=0.0),
               dict(thickness=0.2, estimator="paper"), dict(thickness=0.3, directions=6, stack_capacity=4)]


@pytest.mark.parametrize("settings", THICK_CASES, ids=[str(c) for c in THICK_CASES])
@pytest.mark.parametrize("use_normals", [False, True], ids=["depth", "normals"])
def test_thickness_matches_the_twin(ctx, board_frame, settings, use_normals):
    normals = board_frame.normals if use_normals else None
    gpu = lsao_gl.ambient_obscurance(board_frame.depth, board_frame.projection, normals=normals, ctx=ctx, **settings)
    view_z = numpy_twin.linearize(board_frame.depth, board_frame.projection)
    ref = numpy_twin.reference_obscurance(view_z, board_frame.projection, lsao_gl.Settings(**settings), normals=normals)
    assert np.abs(gpu - ref).max() < 1e-4
    none = lsao_gl.ambient_obscurance(board_frame.depth, board_frame.projection, normals=normals, ctx=ctx,
                                      **{k: v for k, v in settings.items() if not k.startswith("thickness")})
    assert np.abs(gpu - none).max() > 1e-3     # the prior does something here


def test_a_thin_board_stops_hiding_what_lies_far_behind_it(ctx, board_frame):
    for normals in (False, True):
        none = _run(ctx, board_frame, normals=normals)[0]
        thin = _run(ctx, board_frame, normals=normals, thickness=0.2)[0]
        # a broken link removes the solid joining the board to the wall; where a piece's exact hit
        # gives way to a vertex's own distance a pixel may darken, by rounding-sized amounts only
        assert (thin - none).min() > -1e-3
        assert (thin - none).max() > 0.005 and (thin - none).mean() > 0


def test_thickness_leaves_open_planes_and_the_crease_alone(ctx):
    for tilt in (0, 60, 85):
        frame = analytic.plane_frame((64, 64), tilt, fov=min(60.0, 1.6 * (90 - tilt)))
        none = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, ctx=ctx)
        for settings in (dict(thickness=0.0), dict(thickness=0.01, thickness_mode="relative")):
            v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, ctx=ctx, **settings)
            # the steps of a plane, however grazing, are what its slope explains: no link breaks
            assert np.abs(v - none).max() < 1e-6, (tilt, settings)
    case = analytic.crease_case(size=(96, 96))
    none = lsao_gl.ambient_obscurance(case.frame.depth, case.frame.projection, normals=case.frame.normals,
                                      radius=0.5, ctx=ctx)
    for t in (0.2, 1.0):   # (a zero slab breaks the corner step itself: a crack)
        v = lsao_gl.ambient_obscurance(case.frame.depth, case.frame.projection, normals=case.frame.normals,
                                       radius=0.5, ctx=ctx, thickness=t)
        assert np.abs(v - none).max() < 1e-6      # a connected surface has no step to break


# ---- bent normals ---------------------------------------------------------------------------

@pytest.mark.parametrize("settings,use_normals", [(dict(), False), (dict(), True),
                                                  (dict(directions=6, thickness=0.2), True),
                                                  (dict(falloff="quadratic"), False)],
                         ids=["default-depth", "default-normals", "K=6 thick-normals", "quadratic-depth"])
def test_bent_normals_match_the_twin(ctx, demo_frame, use_normals, settings):
    v, bent, _, _ = _run(ctx, demo_frame, normals=use_normals, bent_normals=True, **settings)
    view_z = numpy_twin.linearize(demo_frame.depth, demo_frame.projection)
    ref_v, ref_b = numpy_twin.reference_bent_normals(view_z, demo_frame.projection, lsao_gl.Settings(**settings),
                                                     normals=demo_frame.normals if use_normals else None)
    angle = _angle(_unit(bent), ref_b)
    # half floats: a unit vector's components are rounded to ~5e-4 (0.03 degrees)
    assert angle.mean() < 0.01 and angle.max() < 0.1
    assert np.abs(bent[..., 3] - ref_v).max() < 1e-3          # w holds V


@pytest.mark.parametrize("tilt", [0, 45, 80])
def test_an_open_plane_bends_nowhere(ctx, tilt):
    frame = analytic.plane_frame((64, 64), tilt, fov=min(60.0, 1.6 * (90 - tilt)))
    v, bent, _, _ = _run(ctx, frame, bent_normals=True)
    angle = _angle(_unit(bent), frame.normals)
    # without the azimuthal density of screen-even slices this was ~2 degrees off at the corners;
    # left out: the outermost texels, which lose the orientations whose taps fall outside, and
    # texels the plane's far edge darkens (V < 0.999, a known artefact of the visibility itself)
    inner = np.zeros_like(v, bool)
    inner[1:-1, 1:-1] = True
    open_ = inner & (v > 0.999)
    assert open_.mean() > 0.9
    # measured at the defaults (K = 8 in 2x2 interleaved sets): mean <= 0.052, max 0.21 degrees
    # (half floats alone round a unit vector by ~0.03 degrees)
    assert angle[open_].mean() < 0.1 and angle[open_].max() < 0.3
    assert angle.max() < 5.0


def test_a_crease_bends_away_from_the_other_face(ctx):
    case = analytic.crease_case(size=(96, 96))
    _, bent, _, _ = _run(ctx, case.frame, bent_normals=True, radius=0.5)
    b = _unit(bent)
    floor_n = case.frame.normals[case.frame.object_id == 0][0]     # view space
    wall_n = case.frame.normals[case.frame.object_id == 1][0]
    d = case.distance
    near = case.floor & (d > 0.05) & (d < 0.3)
    far = case.floor & (d > 1.2)
    # on the floor near the wall the bent normal leans toward the wall's normal (away from it)
    lean_near = np.sum(b[near] * wall_n, -1).mean()
    lean_far = np.sum(b[far] * wall_n, -1).mean()
    assert lean_near > lean_far + 0.05
    assert np.sum(b[near] * floor_n, -1).mean() > 0.8


# ---- multi-bounce and specular occlusion ----------------------------------------------------

def test_multi_bounce_is_the_papers_fit(ctx, demo_frame):
    albedo = np.array([0.0, 0.5, 1.0])
    v, _, mb, _ = _run(ctx, demo_frame, multi_bounce=True, albedo=albedo)
    a, b, c = 2.0404 * albedo - 0.3324, -4.7951 * albedo + 0.6417, 2.7552 * albedo + 0.6903
    vv = v[..., None]
    expected = np.maximum(vv, ((vv * a + b) * vv + c) * vv)
    assert np.abs(mb[..., :3] - expected).max() < 2e-3
    assert np.abs(mb[..., 0] - v).max() < 2e-3                # black albedo: no bounce
    assert (mb[..., 2] >= v - 1e-3).all() and (mb[..., 2] - v).max() > 0.02


def test_specular_occlusion(ctx):
    plane = analytic.plane_frame((48, 48), 30)
    _, _, _, so = _run(ctx, plane, specular_occlusion=True, roughness=0.5)
    assert so.min() > 0.98                                    # nothing to occlude
    case = analytic.crease_case(size=(96, 96))
    results = {}
    for r in (0.2, 0.8):
        _, _, _, so = _run(ctx, case.frame, specular_occlusion=True, roughness=r, radius=0.5)
        results[r] = so[..., 0]
        assert 0.0 <= so.min() and so.max() <= 1.0
    near = case.floor & (case.distance < 0.2)
    assert results[0.8][near].mean() < 0.97                  # a rough lobe reaches the wall


def test_roughness_texture_equals_the_constant(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth, nrm = _textures(ctx, demo_frame)
    rough = ctx.texture((w, h), 1, np.full((h, w), 0.3, np.float32).tobytes(), dtype="f4")
    with LSAOPass(ctx, (w, h), specular_occlusion=True) as ao:
        ao.run(depth, demo_frame.projection, nrm, linear_depth=False, roughness=0.3)
        a = ao.specular_occlusion.read()
        ao.run(depth, demo_frame.projection, nrm, linear_depth=False, roughness=rough)
        assert a == ao.specular_occlusion.read()
    for tex in (depth, nrm, rough):
        tex.release()


# ---- validation -----------------------------------------------------------------------------

@pytest.mark.parametrize("settings, message", [
    (dict(thickness=-1.0), "thickness"), (dict(thickness=float("nan")), "thickness"),
    (dict(thickness=0.1, occluders="largest"), "stack"), (dict(thickness_mode="sideways"), "thickness_mode"),
    (dict(bent_normals=True, estimator="paper"), "cosine"), (dict(specular_occlusion=True, estimator="horizon"), "cosine"),
])
def test_bad_settings(settings, message):
    with pytest.raises(ValueError, match=message):
        lsao_gl.Settings(**settings)


def test_bool_options_refuse_other_types():
    with pytest.raises(TypeError, match="bent_normals"):
        lsao_gl.Settings(bent_normals=1)


def test_missing_or_unasked_lighting_inputs(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth, nrm = _textures(ctx, demo_frame)
    try:
        with LSAOPass(ctx, (w, h), multi_bounce=True) as ao:
            with pytest.raises(ValueError, match="albedo"):
                ao.run(depth, demo_frame.projection, nrm)
            small = ctx.texture((4, 4), 3, dtype="f1")
            with pytest.raises(ValueError, match="expected"):
                ao.run(depth, demo_frame.projection, nrm, albedo=small)
            small.release()
        with LSAOPass(ctx, (w, h), specular_occlusion=True) as ao:
            with pytest.raises(ValueError, match="roughness"):
                ao.run(depth, demo_frame.projection, nrm)
            with pytest.raises(ValueError, match="roughness"):
                ao.run(depth, demo_frame.projection, nrm, roughness=1.5)
        with LSAOPass(ctx, (w, h)) as ao:
            with pytest.raises(ValueError, match="multi_bounce"):
                ao.run(depth, demo_frame.projection, nrm, albedo=nrm)
    finally:
        depth.release()
        nrm.release()


def test_every_new_setting_has_a_role():
    names = {f.name for f in dataclasses.fields(lsao_gl.Settings)}
    assert {"thickness", "thickness_mode", "bent_normals", "multi_bounce", "specular_occlusion"} <= names
    assert names == set(lsao_gl.lsao_pass.GPU_ROLES)


# ---- renderer views -------------------------------------------------------------------------

def test_renderer_asks_for_an_output_only_in_its_view(ctx):
    from lsao_gl.render import Camera, courtyard
    from lsao_gl.render.renderer import Renderer
    scene = courtyard()
    camera = Camera.framing(scene.bounds)
    camera.zoom(0.6)
    r = Renderer(ctx, scene, (64, 40), guard_band=4, radius=2.0)
    try:
        r.render(camera, "lit")
        lit = r.read()
        assert r.ao.bent_normals is None and r.ao.multi_bounce is None and r.ao.specular_occlusion is None
        r.render(camera, "bent_normals")
        bent = np.frombuffer(r.ao.bent_normals.read(), np.float16).reshape(40, 64, 4)[..., :3].astype(np.float32)
        shown = r.read()
        ground = shown.sum(-1) > 0                                  # the view draws sky black
        assert ground.mean() > 0.3 and r.ao.multi_bounce is None
        assert np.abs(shown - (bent * 0.5 + 0.5))[ground].max() < 1e-3
        r.render(camera, "multi_bounce")
        bounced = r.read()
        assert (bounced >= lit - 1e-3).all() and (bounced - lit).max() > 0.01   # light comes back (half floats)
        r.render(camera, "specular_occlusion")
        so = r.read()
        assert 0.0 <= so.min() and so.max() <= 1.0 and so.std() > 0.01
        r.render(camera, "lit")
        assert r.ao.bent_normals is None and np.array_equal(r.read(), lit)
        r.update(estimator="horizon")
        with pytest.raises(ValueError, match="cosine"):
            r.render(camera, "bent_normals")
    finally:
        r.release()
