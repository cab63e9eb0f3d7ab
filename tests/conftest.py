import pytest

import lsao_gl
from lsao_gl.testing import analytic
from lsao_gl.context import BACKENDS


def _try(backend):
    try:
        return lsao_gl.create_context(backend=backend), None
    except Exception as exc:  # the reason is shown in the skip message
        return None, str(exc)


@pytest.fixture(scope="session")
def ctx():
    context, why = _try("egl")
    if context is None:
        pytest.skip(f"no EGL OpenGL 4.3 context: {why}")
    yield context


@pytest.fixture(scope="session", params=BACKENDS)
def any_ctx(request):
    context, why = _try(request.param)
    if context is None:
        pytest.skip(f"backend {request.param} unavailable: {why}")
    yield context


@pytest.fixture(scope="session")
def demo_frame():
    size = (72, 56)
    return analytic.demo_scene().render(analytic.default_camera(size), size)


@pytest.fixture(autouse=True)
def no_gl_errors(request):
    """Every test that touches the shared context leaves no GL error behind."""
    yield
    if "ctx" in request.fixturenames:
        error = request.getfixturevalue("ctx").error
        assert error == "GL_NO_ERROR", f"GL error left by {request.node.nodeid}: {error}"


# The previous default: the line sweep at full resolution, every texel between a set's receivers
# swept. The modules that check the sweep, gather and reconstruction themselves (against the
# float64 twin, analytic integrals, segments, dispatch limits) run with these as the Settings
# defaults; the reduced path has tests/test_reduced.py.
FULL_RESOLUTION = dict(resolution=1.0, dense_occluders=True)


@pytest.fixture
def full_resolution_defaults():
    """``lsao_gl.Settings()`` (and every pass built without those settings) at
    :data:`FULL_RESOLUTION` for the test (its own patch: a test's ``monkeypatch.undo()`` keeps it)."""
    import dataclasses
    from lsao_gl.settings import Settings
    defaults = tuple(FULL_RESOLUTION.get(f.name, f.default) for f in dataclasses.fields(Settings))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Settings.__init__, "__defaults__", defaults)
        assert Settings().resolution == 1.0
        yield
