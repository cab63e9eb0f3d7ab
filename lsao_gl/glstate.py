"""Leaving the app's GL state as it was."""
from __future__ import annotations

from contextlib import contextmanager

import moderngl


def _alive(obj) -> bool:
    return obj is not None and type(getattr(obj, "mglo", None)).__name__ != "InvalidObject"


@contextmanager
def kept_framebuffer(ctx: moderngl.Context):
    """Restore the bound framebuffer and viewport on exit. When none (or a released one) was
    bound, bind framebuffer 0, so that releasing ours never leaves moderngl pointing at a
    deleted framebuffer."""
    previous, viewport = ctx.fbo, ctx.viewport
    try:
        yield
    finally:
        if _alive(previous):
            previous.use()
        else:
            ctx.detect_framebuffer(0).use()
        ctx.viewport = viewport
