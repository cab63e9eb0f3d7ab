import pytest

import lsao_gl
from lsao_gl.context import ContextError


def test_every_present_backend_runs_the_pass(any_ctx, demo_frame):
    assert any_ctx.version_code >= 430
    v = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=any_ctx)
    assert v.shape == demo_frame.depth.shape and 0.0 <= v.min() < 0.95


def test_backends_agree(ctx, any_ctx, demo_frame):
    a = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=ctx)
    b = lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=any_ctx)
    assert abs(a - b).max() < 1e-5


def test_missing_backend_error_names_what_is_missing(monkeypatch):
    import ctypes.util
    from lsao_gl import context
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    monkeypatch.setattr(context, "_egl", lambda require: (_ for _ in ()).throw(OSError("libEGL.so.1 not found")))
    with pytest.raises(ContextError) as info:
        lsao_gl.create_context()
    text = str(info.value)
    assert "egl: libEGL.so.1 not found" in text and "osmesa: libOSMesa not found" in text
    assert "libosmesa6" in text
