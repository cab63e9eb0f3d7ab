"""A text overlay: lines rasterised with Pillow into a texture, drawn over the frame. Re-made
only when the text changes."""
from __future__ import annotations

import moderngl
import numpy as np
from PIL import Image, ImageDraw, ImageFont

_VERTEX = """#version 430
uniform vec2 u_pos;    // lower-left corner in NDC
uniform vec2 u_size;   // size in NDC
out vec2 v_uv;
void main() {
    vec2 corner = vec2(gl_VertexID & 1, gl_VertexID >> 1);
    v_uv = vec2(corner.x, 1.0 - corner.y);
    gl_Position = vec4(u_pos + corner * u_size, 0.0, 1.0);
}"""
_FRAGMENT = """#version 430
uniform sampler2D u_text;
in vec2 v_uv;
out vec4 out_colour;
void main() { out_colour = texture(u_text, v_uv); }"""


class TextOverlay:
    def __init__(self, ctx: moderngl.Context, font_size: int = 14) -> None:
        self.ctx = ctx
        try:
            self.font = ImageFont.load_default(size=font_size)
        except TypeError:          # Pillow < 10.1: the fixed bitmap font
            self.font = ImageFont.load_default()
        self.program = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
        self.vao = ctx.vertex_array(self.program, [])
        self.texture = None
        self._lines: tuple = ()

    def set_lines(self, lines, colours=None) -> None:
        lines = tuple(lines)
        colours = tuple(colours or [(255, 255, 255)] * len(lines))
        if (lines, colours) == self._lines:
            return
        self._lines = (lines, colours)
        if self.texture is not None:
            self.texture.release()
            self.texture = None
        if not lines:
            return
        height = self.font.getbbox("Ag")[3] + 4
        width = max(int(self.font.getlength(line)) for line in lines) + 12
        image = Image.new("RGBA", (width, height * len(lines) + 8), (0, 0, 0, 150))
        draw = ImageDraw.Draw(image)
        for i, (line, colour) in enumerate(zip(lines, colours)):
            draw.text((6, 4 + i * height), line, font=self.font, fill=(*colour, 255))
        self.texture = self.ctx.texture(image.size, 4, np.asarray(image).tobytes())

    def draw(self, framebuffer_size) -> None:
        if self.texture is None:
            return
        fw, fh = framebuffer_size
        tw, th = self.texture.size
        self.program["u_size"].value = (2.0 * tw / fw, 2.0 * th / fh)
        self.program["u_pos"].value = (-1.0 + 16.0 / fw, 1.0 - 2.0 * (th + 8) / fh)
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self.texture.use(0)
        self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4)
        self.ctx.disable(moderngl.BLEND)

    def release(self) -> None:
        if self.texture is not None:
            self.texture.release()
        self.vao.release()
        self.program.release()
