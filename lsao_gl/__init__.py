"""lsao_gl: Line-Sweep Ambient Obscurance (Timonen 2013) as an OpenGL 4.3 compute pass for
moderngl apps.

    ao = lsao_gl.LSAOPass(ctx, (width, height), radius=0.5)
    visibility = ao.run(depth_texture, projection)      # r32f texture, 1 = unoccluded

This package is the pass alone (moderngl + numpy). The demo renderer is ``lsao_gl.render``
(extra [app]), the viewer ``lsao_gl.viewer`` ([viewer]), the reports ``lsao_gl.bench``
([bench]) and the numpy twin and analytic scenes ``lsao_gl.testing``.
"""
from .accumulation import Accumulation
from .context import ContextError, create_context
from .functional import ambient_obscurance, default_context
from .lsao_pass import LSAOPass
from .projection import Projection, look_at, orthographic, perspective, with_guard_band
from .radius import suggest_radius
from .settings import PAPER_ALGORITHM, PRESETS, Settings
from .shaders import ShaderError, ShaderLibrary

__all__ = [
    "Accumulation", "ContextError", "create_context", "ambient_obscurance", "default_context", "LSAOPass",
    "Projection", "look_at", "orthographic", "perspective", "with_guard_band", "PAPER_ALGORITHM", "PRESETS",
    "Settings",
    "ShaderError", "ShaderLibrary", "suggest_radius",
]
__version__ = "0.2.0"
