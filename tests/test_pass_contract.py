"""The pass's contract with an adversarial app (issue 27's fuzz, issue 26's stale reads): every
input checked once and clearly, projections read in one order only, lifetimes that end cleanly,
and a read that has no result behind it refused. docs/robustness.md rows 27.x and 26.x."""
import itertools

import moderngl
import numpy as np
import pytest

import lsao_gl
from lsao_gl import glstate
from lsao_gl.projection import look_at, orthographic, perspective
from lsao_gl.testing import analytic, numpy_twin

PROJ = perspective(60, 1.0, 0.1, 100)


def _texture(ctx, values, dtype="f4"):
    values = np.ascontiguousarray(values, np.float16 if dtype == "f2" else np.float32)
    return ctx.texture(values.shape[::-1], 1, values.tobytes(), dtype=dtype)


_COPY_VS = "#version 430\nvoid main() { gl_Position = vec4(vec2(gl_VertexID & 1, gl_VertexID >> 1) * 4.0 - 1.0, 0.0, 1.0); }"
_COPY_FS = ("#version 430\nuniform sampler2D u_src;\nout float d;\n"
            "void main() { d = texelFetch(u_src, ivec2(gl_FragCoord.xy), 0).r; }")


def msaa_copy(ctx, texture, samples, dtype="f4"):
    """A multisampled float texture whose every sample holds ``texture``'s texel."""
    ms = ctx.texture(texture.size, 1, dtype=dtype, samples=samples)
    fbo = ctx.framebuffer([ms])
    prog = ctx.program(vertex_shader=_COPY_VS, fragment_shader=_COPY_FS)
    vao = ctx.vertex_array(prog, [])
    with glstate.kept_framebuffer(ctx):
        fbo.use()
        fbo.viewport = (0, 0, *texture.size)
        texture.use(0)
        prog["u_src"].value = 0
        vao.render(moderngl.TRIANGLES, vertices=3)
    for obj in (vao, prog, fbo):
        obj.release()
    return ms


@pytest.fixture(scope="module")
def library(ctx):
    shaders = lsao_gl.ShaderLibrary(ctx)
    yield shaders
    shaders.release()


# ---- 27.1 / 27.2: window depth in a float texture, range-checked per texture ------------------

@pytest.mark.parametrize("samples", [0, 2, 4])
def test_float_window_depth_out_of_range_is_refused_multisampled_too(ctx, samples):
    # A multisampled float texture used to skip the check: V = 1 everywhere, with no word.
    ms = ctx.texture((16, 16), 1, dtype="f4", samples=samples)
    fbo = ctx.framebuffer([ms])
    fbo.clear(5.0, 0.0, 0.0, 0.0)
    try:
        with lsao_gl.LSAOPass(ctx, (16, 16)) as p:
            with pytest.raises(ValueError, match=r"\[5, 5\].*pass linear_depth=True"):
                p.run(ms, PROJ, linear_depth=False)
            fbo.clear(0.5, 0.0, 0.0, 0.0)      # the same texture, now window depth: accepted
            p.run(ms, PROJ, linear_depth=False)
            assert p.read().min() == 1.0       # a plane facing the eye
    finally:
        fbo.release()
        ms.release()


def test_multisampled_window_depth_matches_single_sampled(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    single = _texture(ctx, demo_frame.depth)
    ms = msaa_copy(ctx, single, 4)
    try:
        with lsao_gl.LSAOPass(ctx, (w, h)) as p:
            p.run(single, demo_frame.projection, linear_depth=False)
            a = p.read()
            p.run(ms, demo_frame.projection, linear_depth=False)
            assert p.read().tobytes() == a.tobytes()
    finally:
        single.release()
        ms.release()


def test_each_new_texture_is_checked_once(ctx, monkeypatch):
    good, bad = _texture(ctx, np.full((16, 16), 0.5)), _texture(ctx, np.full((16, 16), 5.0))
    calls = []
    with lsao_gl.LSAOPass(ctx, (16, 16)) as p:
        check = p._check_window_depth_texture
        monkeypatch.setattr(p, "_check_window_depth_texture", lambda d: (calls.append(d.glo), check(d)))
        for _ in range(3):
            p.run(good, PROJ, linear_depth=False)
        assert calls == [good.glo]           # read back once, not per frame
        # A new texture after a good run used to come out all sky: the check ran once per pass.
        with pytest.raises(ValueError, match="pass linear_depth=True"):
            p.run(bad, PROJ, linear_depth=False)
        # Another wrapper of the same GL texture (ctx.external_texture) is the same texture.
        again = ctx.external_texture(good.glo, good.size, 1, 0, "f4")
        p.run(again, PROJ, linear_depth=False)
        assert calls == [good.glo, bad.glo]
        # update(guard_band=2) needs a larger input: a new texture, checked again.
        p.update(guard_band=2)
        wide = _texture(ctx, np.full((20, 20), 5.0))
        with pytest.raises(ValueError, match="pass linear_depth=True"):
            p.run(wide, lsao_gl.with_guard_band(PROJ, (16, 16), 2), linear_depth=False)
        # A released texture's GL name comes back for the next one: that one is new, checked.
        p.update(guard_band=0)
        name = good.glo
        good.release()
        reused = _texture(ctx, np.full((16, 16), 7.0))
        if reused.glo == name:
            with pytest.raises(ValueError, match=r"\[7, 7\]"):
                p.run(reused, PROJ, linear_depth=False)
    for t in (bad, wide, reused):
        t.release()


# ---- 27.3: projections in GL memory order, decided unambiguously ------------------------------

NEARS = [1e-3, 0.01, 0.1, 0.25, 0.4, 0.5, 1.0, 2.0, 10.0]
FARS = [None, 0.5, 1.0, 2.0, 10.0, 100.0, 1e4]


def _forms(m):
    """The matrix in math order, in GL memory order (its transpose) and flat as written to GL."""
    return {"math": m, "gl": m.T.copy(), "flat": m.T.ravel().copy()}


@pytest.mark.parametrize("reversed_z", [False, True], ids=["standard", "reversed"])
def test_every_perspective_reads_the_same_in_either_order(reversed_z):
    # Reversed Z with near 0.5 and an infinite far plane (or near 0.25, far 0.5) has |m[2][3]| = 1,
    # as its w row: both orders used to score alike, and the transpose was refused ("-z").
    checked = 0
    for near, far, aspect in itertools.product(NEARS, FARS, (1.0, 1.7)):
        if far is not None and far <= near:
            continue
        m = perspective(60.0, aspect, near, far, reversed_z=reversed_z)
        for name, form in _forms(m).items():
            p = lsao_gl.Projection(form)
            assert np.array_equal(p.matrix, m), (near, far, name)
            assert p.reversed_z == reversed_z and p.perspective
            checked += 1
    assert checked > 200


@pytest.mark.parametrize("reversed_z", [False, True], ids=["standard", "reversed"])
def test_every_orthographic_reads_the_same_in_either_order(reversed_z):
    for near, far, half in itertools.product(NEARS, [0.5, 1.0, 2.0, 100.0], (0.5, 1.0, 3.0)):
        if far <= near:
            continue
        m = orthographic(half, 1.3, near, far, reversed_z=reversed_z)
        for name, form in _forms(m).items():
            p = lsao_gl.Projection(form)
            assert np.array_equal(p.matrix, m), (near, far, name)
            assert p.reversed_z == reversed_z and not p.perspective


def test_the_issues_projections():
    for m in (perspective(60.0, 1.0, 0.5, None, reversed_z=True), perspective(60.0, 1.0, 0.25, 0.5, reversed_z=True)):
        assert np.array_equal(lsao_gl.Projection(m.T).matrix, m)
    # one that shows nothing in front of the eye either way is still refused
    with pytest.raises(ValueError, match="-z"):
        lsao_gl.Projection(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, -0.2], [0, 0, 1, 0]]))


# ---- 27.4: open planes: half-float depth refused; the paper estimator's fixed tangent ------------

@pytest.mark.parametrize("samples", [0, 4])
def test_half_float_depth_is_refused_in_one_line(ctx, samples):
    # r16f linear depth used to darken an open floor to 0.9865 (0.9352 at strength 8).
    tex = ctx.texture((16, 16), 1, dtype="f2", samples=samples)
    try:
        with lsao_gl.LSAOPass(ctx, (16, 16)) as p:
            for linear in (True, False):
                with pytest.raises(ValueError) as info:
                    p.run(tex, PROJ, linear_depth=linear)
                assert "half-float" in str(info.value) and "f4" in str(info.value) and "\n" not in str(info.value)
            assert ctx.error == "GL_NO_ERROR"
    finally:
        tex.release()


def _pitched_floor():
    """The issue's view: 78x18, fov 50.07, near 0.1236, infinite far, 0.59 above a floor,
    pitched 42.1 degrees down."""
    size, height, pitch = (78, 18), 0.59, -42.1
    projection = perspective(50.07, size[0] / size[1], 0.1236, None)
    target = (0.0, height + np.tan(np.radians(pitch)) * 10.0, -10.0)
    camera = analytic.Camera(look_at((0.0, height, 0.0), target), projection)
    return analytic.AnalyticScene([analytic.Plane((0, 0, 0), (0, 1, 0))]).render(camera, size)


def test_paper_estimator_darkens_only_beyond_its_fixed_tangent(ctx):
    # The 0.968 of the issue is the paper's depth-only estimator as designed, not a tolerance
    # defect: it measures each slice from a fixed tangent (sine -0.85) instead of the surface's,
    # so a plane seen more than asin(0.85) = 58 degrees from its normal rises above it on the
    # side toward the eye, while the other side cannot cancel below the tangent (measured:
    # texels darker than 0.99 lie at 65 to 81 degrees; every texel below 55 degrees is >= 0.9986).
    # The shaders match the float64 twin there; the estimators with normals see it open.
    frame = _pitched_floor()
    s = lsao_gl.Settings(estimator="paper", radius=1.7055, resolution=1.0, dense_occluders=True)
    v = lsao_gl.ambient_obscurance(frame.depth, frame.projection, settings=s, ctx=ctx)
    twin = numpy_twin.reference_obscurance(numpy_twin.linearize(frame.depth, frame.projection), frame.projection, s)
    assert np.abs(v - twin).max() < 1e-6
    h, w = frame.depth.shape
    ty, tx = np.mgrid[0:h, 0:w]
    p = lsao_gl.Projection(frame.projection).view_position(tx, ty, frame.view_z, (w, h))
    incidence = np.degrees(np.arccos(np.sum(-p / np.linalg.norm(p, axis=-1, keepdims=True) * frame.normals, -1)))
    assert (frame.object_id == 0).all()
    assert v.min() < 0.99                                  # the issue's darkening, still there
    assert incidence[v < 0.99].min() > np.degrees(np.arcsin(0.85))
    assert v[incidence < 55.0].min() >= 0.99
    for estimator in ("horizon", "cosine"):
        assert lsao_gl.ambient_obscurance(frame.depth, frame.projection, estimator=estimator, radius=1.7055,
                                          ctx=ctx).min() >= 0.99


# ---- 27.5: after release(); the visibility texture across update() --------------------------

def _live_names(kinds=("Texture", "Buffer", "Sampler")) -> dict:
    gl = glstate.gl_library()
    return {k: sum(1 for n in range(1, 2048) if getattr(gl, f"glIs{k}")(n)) for k in kinds}


def test_every_method_after_release_is_one_runtime_error(ctx):
    if glstate.gl_library() is None:
        pytest.skip("no GL library to count objects with")
    depth = _texture(ctx, np.full((16, 16), 0.5))
    p = lsao_gl.LSAOPass(ctx, (16, 16))
    p.run(depth, PROJ, linear_depth=False)
    p.release()
    before = _live_names()
    for name, call in (("run", lambda: p.run(depth, PROJ)), ("read", p.read), ("update", lambda: p.update(radius=2.0)),
                       ("resize", lambda: p.resize((8, 8))), ("work_counts", p.work_counts)):
        with pytest.raises(RuntimeError, match=rf"^LSAOPass\.{name}\(\) after release\(\)$"):
            call()
    assert _live_names() == before            # resize allocated nothing (it made 7 buffers and a texture)
    p.release()                               # still idempotent
    depth.release()


def test_visibility_texture_survives_a_rebuilding_update(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth = _texture(ctx, demo_frame.depth)
    with lsao_gl.LSAOPass(ctx, (w, h), resolution=1.0) as p:
        held = p.run(depth, demo_frame.projection, linear_depth=False)
        p.update(directions=16, interleave=4, bent_normals=True)       # layout: everything else rebuilt
        assert p.visibility is held and glstate.alive(held)
        assert p.run(depth, demo_frame.projection, linear_depth=False) is held
        with lsao_gl.LSAOPass(ctx, (w, h), settings=p.settings) as fresh:
            fresh.run(depth, demo_frame.projection, linear_depth=False)
            assert fresh.read().tobytes() == p.read().tobytes()
        p.resize((w - 2, h))                  # a new size: a new texture, the old one released
        assert p.visibility is not held and not glstate.alive(held)
    depth.release()


# ---- 26.2: no stale or empty reads ----------------------------------------------------------

def test_a_read_without_a_current_result_is_refused(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth = _texture(ctx, demo_frame.depth)
    with lsao_gl.LSAOPass(ctx, (w, h)) as p:
        with pytest.raises(RuntimeError, match=r"^run\(\) first: no run\(\) yet$"):
            p.read()                                     # it used to return zeros: all occluded
        p.run(depth, demo_frame.projection, linear_depth=False)
        first = p.read()
        p.update(radius=p.settings.radius, directions=p.settings.directions)   # nothing changes: kept
        assert p.read().tobytes() == first.tobytes()
        p.update(directions=16, strength=1.5)           # the README's snippet
        with pytest.raises(RuntimeError, match=r"^run\(\) first: update\(\) rebuilt the output$"):
            p.read()
        p.run(depth, demo_frame.projection, linear_depth=False)
        v15 = p.read()
        p.update(strength=1.0)          # applied per run: the texture still holds V^1.5, not V
        with pytest.raises(RuntimeError, match=r"^run\(\) first: update\(\) changed strength since the last run$"):
            p.read()
        p.run(depth, demo_frame.projection, linear_depth=False)
        assert np.abs(p.read() ** 1.5 - v15).max() < 1e-6
        p.resize((w, h - 1))
        with pytest.raises(RuntimeError, match=r"^run\(\) first: resize\(\) reallocated the output$"):
            p.read()
    depth.release()


def test_a_failed_run_leaves_no_result(ctx):
    good, bad = _texture(ctx, np.full((16, 16), 0.5)), _texture(ctx, np.full((16, 16), 5.0))
    with lsao_gl.LSAOPass(ctx, (16, 16)) as p:
        p.run(good, PROJ, linear_depth=False)
        with pytest.raises(ValueError):
            p.run(bad, PROJ, linear_depth=False)
        with pytest.raises(RuntimeError, match="run\\(\\) first: the last run\\(\\) failed"):
            p.read()
    good.release()
    bad.release()


# ---- 26.3: the size limit names guard_band, before any GL work -------------------------------

def test_size_limit_names_guard_band_the_same_way_before_any_gl_work(ctx):
    if glstate.gl_library() is None:
        pytest.skip("no GL library to count objects with")
    before = _live_names()
    with pytest.raises(ValueError) as from_pass:
        lsao_gl.LSAOPass(ctx, (8000, 10), guard_band=100)
    assert _live_names() == before                        # it used to make a sampler first, and leak it
    depth = np.full((210, 8200), 0.5, np.float32)
    with pytest.raises(ValueError) as from_numpy:
        lsao_gl.ambient_obscurance(depth, PROJ, guard_band=100, ctx=object())   # before the context is used
    assert str(from_pass.value) == str(from_numpy.value)
    assert str(from_pass.value) == ("the depth input, size 8000x10 plus guard_band 100 on each side, is 8200x210: "
                                    "beyond 8192 texels per side (guard_band at most 96 at this size)")
    with lsao_gl.LSAOPass(ctx, (8000, 4)) as p:
        with pytest.raises(ValueError, match="guard_band 97 on each side"):
            p.update(guard_band=97)
        assert p.settings.guard_band == 0 and p.input_size == (8000, 4)    # unchanged, still usable
        p.update(guard_band=96)
        assert p.input_size == (8192, 196)


# ---- 26.7: a preset's overrides as settings ---------------------------------------------------

def test_settings_take_a_preset_dict_or_name_settings_preset(ctx):
    with lsao_gl.LSAOPass(ctx, (16, 16), settings=lsao_gl.PRESETS["low"]) as p:
        assert p.settings == lsao_gl.Settings.preset("low")
    with lsao_gl.LSAOPass(ctx, (16, 16), settings=lsao_gl.PRESETS["ultra"], radius=2.0) as p:
        assert p.settings == lsao_gl.Settings.preset("ultra", radius=2.0)
    with lsao_gl.LSAOPass(ctx, (16, 16), settings=lsao_gl.PAPER_ALGORITHM) as p:
        assert (p.settings.estimator, p.settings.occluders, p.settings.interleave) == ("paper", "largest", 1)
    for bad in ("low", 42):
        with pytest.raises(TypeError, match=r"Settings\.preset\(name\)"):
            lsao_gl.LSAOPass(ctx, (16, 16), settings=bad)
    with pytest.raises(TypeError, match="unknown setting"):
        lsao_gl.LSAOPass(ctx, (16, 16), settings={"colour": "red"})


# ---- 27.8: the small API points ---------------------------------------------------------------

def test_frame_takes_numpy_integers_and_refuses_huge_ones(ctx, demo_frame):
    h, w = demo_frame.depth.shape
    depth = _texture(ctx, demo_frame.depth)
    with lsao_gl.LSAOPass(ctx, (w, h)) as p:
        p.run(depth, demo_frame.projection, linear_depth=False, frame=3)
        plain = p.read()
        for frame in (np.int64(3), np.uint8(3), np.int32(3)):
            p.run(depth, demo_frame.projection, linear_depth=False, frame=frame)
            assert p.read().tobytes() == plain.tobytes()
        for frame in (10 ** 400, -(2 ** 53)):
            with pytest.raises(ValueError, match=r"frame must be an integer in \(-2\*\*53, 2\*\*53\)"):
                p.run(depth, demo_frame.projection, linear_depth=False, frame=frame)
        for frame in (1.5, np.float64(3.0), True):
            with pytest.raises(TypeError, match="frame must be an integer or None"):
                p.run(depth, demo_frame.projection, linear_depth=False, frame=frame)
    depth.release()


@pytest.mark.parametrize("option", ["multi_bounce", "specular_occlusion"])
def test_ambient_obscurance_names_the_pass_for_lighting_outputs(option):
    # It used to say "pass run(..., albedo=texture)", an argument this function does not have.
    with pytest.raises(ValueError) as info:
        lsao_gl.ambient_obscurance(np.full((16, 16), 0.5, np.float32), PROJ, ctx=object(), resolution=1.0,
                                   **{option: True})
    assert f"LSAOPass(ctx, size, {option}=True)" in str(info.value)


def test_suggest_radius_names_linear_depth_for_window_depth_out_of_range(ctx):
    with pytest.raises(ValueError, match="pass linear_depth=True"):      # it said "every texel is sky"
        lsao_gl.suggest_radius(np.full((16, 16), 3.0, np.float32), PROJ)
    tex = _texture(ctx, np.full((16, 16), 3.0))
    with pytest.raises(ValueError, match="pass linear_depth=True"):
        lsao_gl.suggest_radius(tex, PROJ)
    assert lsao_gl.suggest_radius(np.full((16, 16), 3.0, np.float32), PROJ, linear_depth=True) > 0
    tex.release()


# ---- the property test: MSAA and half-float depth, strength, frames, update and resize --------

from hypothesis import HealthCheck, event, given, settings as hypothesis_settings, strategies as st  # noqa: E402

_SCENES: dict = {}


def _scene_depth(size, linear: bool) -> tuple:
    """The demo scene at ``size`` (cached): window or linear depth, and its projection."""
    if size not in _SCENES:
        _SCENES[size] = analytic.demo_scene().render(analytic.default_camera(size), size)
    frame = _SCENES[size]
    if linear:
        return np.where(np.isnan(frame.view_z), np.inf, -frame.view_z).astype(np.float32), frame.projection
    return frame.depth.copy(), frame.projection


def _inputs(ctx, data, size, guard_band):
    """A depth texture for an output of ``size``: what the app might pass, drawn."""
    w, h = size[0] + 2 * guard_band, size[1] + 2 * guard_band
    linear = data.draw(st.booleans(), "linear")
    depth, projection = _scene_depth((w, h), linear)
    junk = data.draw(st.lists(st.tuples(st.integers(0, h - 1), st.integers(0, w - 1),
                                        st.sampled_from([np.nan, np.inf, -np.inf])), max_size=4), "junk")
    for y, x, value in junk:                      # non-finite texels are sky, never an error
        depth[y, x] = value
    out_of_range = not linear and data.draw(st.integers(0, 3), "window depth out of range") == 0
    if out_of_range:
        depth[data.draw(st.integers(0, h - 1)), data.draw(st.integers(0, w - 1))] = 5.0
    dtype = data.draw(st.sampled_from(["f4", "f4", "f4", "f4", "f2"]), "dtype")
    samples = data.draw(st.sampled_from([0, 2, 4]), "samples")
    single = _texture(ctx, depth, dtype)
    texture = msaa_copy(ctx, single, samples, dtype) if samples else single
    return texture, single, projection, linear, dtype, out_of_range


@hypothesis_settings(max_examples=60, deadline=None, derandomize=True,
                     suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_any_input_strength_frame_update_and_resize(ctx, library, data):
    size = (data.draw(st.integers(1, 20), "width"), data.draw(st.integers(1, 14), "height"))
    choice = dict(directions=st.sampled_from([2, 4, 8]), interleave=st.sampled_from([1, 2]),
                  estimator=st.sampled_from(["cosine", "paper"]), guard_band=st.integers(0, 2),
                  strength=st.floats(0.125, 8.0), radius=st.floats(0.2, 3.0))
    settings = lsao_gl.Settings(**{k: data.draw(v, k) for k, v in choice.items() if k != "estimator"},
                                estimator=data.draw(choice["estimator"], "estimator"))
    frame = data.draw(st.one_of(st.none(), st.integers(-10 ** 6, 10 ** 6), st.just(np.int64(7))), "frame")
    made = []
    with lsao_gl.LSAOPass(ctx, size, settings=settings, shaders=library) as p:
        for step in range(2):
            texture, single, projection, linear, dtype, out_of_range = _inputs(ctx, data, p.size, p.guard_band)
            made += [texture, single]
            event("half-float refused" if dtype == "f2" else "out of range refused" if out_of_range else
                  f"ran, {texture.samples} samples")
            if dtype == "f2":
                with pytest.raises(ValueError, match="half-float"):
                    p.run(texture, projection, linear_depth=linear, frame=frame)
            elif out_of_range:
                with pytest.raises(ValueError, match="pass linear_depth=True"):
                    p.run(texture, projection, linear_depth=linear, frame=frame)
            else:
                assert p.run(texture, projection, linear_depth=linear, frame=frame) is p.visibility
                v = p.read()
                assert v.shape == (p.size[1], p.size[0]) and np.isfinite(v).all() and 0 <= v.min() and v.max() <= 1
                p.run(single, projection, linear_depth=linear, frame=frame)        # MSAA of equal samples
                assert p.read().tobytes() == v.tobytes()
                with lsao_gl.LSAOPass(ctx, p.size, settings=p.settings, shaders=library) as fresh:
                    fresh.run(single, projection, linear_depth=linear, frame=frame)
                    assert fresh.read().tobytes() == v.tobytes()               # an updated pass is a fresh one
                strength = p.settings.strength
                p.update(strength=1.0)
                if strength != 1.0:
                    with pytest.raises(RuntimeError, match="run\\(\\) first"):
                        p.read()
                p.run(single, projection, linear_depth=linear, frame=frame)
                assert np.abs(p.read().astype(np.float64) ** strength - v).max() <= 1e-6
            # then an update or a resize, drawn
            if data.draw(st.booleans(), "resize"):
                p.resize((data.draw(st.integers(1, 20), "new width"), data.draw(st.integers(1, 14), "new height")))
            else:
                p.update(**{k: data.draw(choice[k], k) for k in data.draw(
                    st.sets(st.sampled_from(sorted(choice)), min_size=1, max_size=3), "changed")})
    for t in made:
        if glstate.alive(t):
            t.release()
