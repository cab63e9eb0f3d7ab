"""The same drop-in with moderngl-window: a WindowConfig app gains AO through
lsao_gl.moderngl_window.AOEffect (the lines marked `# + AO`), which keeps its depth target and
AO pass the size of the window when it is resized.

    python examples/moderngl_window_app.py                      # a resizable window
    python examples/moderngl_window_app.py --window headless --backend egl --frames 3   # no display
    python examples/moderngl_window_app.py --window headless --backend egl --frames 1 --out f.png  # and save it

It writes no files unless given --out.
"""
import sys
from pathlib import Path

import moderngl
import moderngl_window as mglw
import numpy as np
import pyrr
from PIL import Image

from lsao_gl.moderngl_window import AOEffect  # + AO
from minimal_app import FRAGMENT, VERTEX, scene_mesh


class App(mglw.WindowConfig):
    gl_version = (4, 3)
    window_size = (640, 400)
    aspect_ratio = None          # the viewport follows the window (no letterbox after a resize)
    resizable = True
    title = "moderngl-window + lsao_gl"

    @classmethod
    def add_arguments(cls, parser):
        parser.add_argument("--frames", type=int, default=0, help="close after this many frames (0: run until closed)")
        parser.add_argument("--out", help="save the last frame to this PNG (needs --frames)")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        if self.argv.out and self.argv.frames <= 0:      # a frame to save must be a last frame
            sys.exit("moderngl_window_app.py: error: --out saves the last frame: give --frames N too")
        mesh = scene_mesh()
        data = np.hstack([mesh.vertices, mesh.vertex_normals]).astype("f4")
        self.prog = self.ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
        self.vao = self.ctx.vertex_array(self.prog, [(self.ctx.buffer(data.tobytes()), "3f 3f", "in_position", "in_normal")])
        self.ao = AOEffect(self.wnd, radius=1.0)   # + AO
        self.frames = 0

    def on_render(self, time, frame_time):
        w, h = self.wnd.buffer_size
        proj = pyrr.matrix44.create_perspective_projection(50.0, w / h, 0.5, 30.0, dtype="f4")
        eye = (5.0 * np.sin(time * 0.3), 3.5, 5.0 * np.cos(time * 0.3))
        view = pyrr.matrix44.create_look_at(eye, (0.0, 0.3, 0.0), (0.0, 1.0, 0.0), dtype="f4")
        self.prog["mvp"].write(view @ proj)
        self.prog["model_view"].write(view)
        self.prog["light"].value = tuple(pyrr.vector.normalise(view[:3, :3].T @ np.array([0.4, 1.0, 0.3])))
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.prog["use_ao"].value = 0
        with self.ao.depth_pass():               # + AO: the depth pre-pass into the effect's target
            self.vao.render()
        self.ao.run(proj).use(1)                 # + AO
        self.prog["ao"].value = 1                # + AO
        self.prog["use_ao"].value = 1
        self.wnd.use()
        self.ctx.clear(0.6, 0.7, 0.8)
        self.vao.render()
        self.frames += 1
        if self.frames == self.argv.frames:
            if self.argv.out:
                w, h = self.wnd.fbo.size                 # the frame just drawn, before the buffers swap
                pixels = np.frombuffer(self.wnd.fbo.read(components=3), np.uint8).reshape(h, w, 3)
                Path(self.argv.out).parent.mkdir(parents=True, exist_ok=True)   # out/mglw.png on a fresh clone
                Image.fromarray(pixels[::-1]).save(self.argv.out)   # GL rows are bottom-up
            self.wnd.close()

    def on_resize(self, width, height):
        self.ao.resize()                         # + AO (depth_pass() would notice the new size too)

    def on_close(self):
        self.ao.release()                        # + AO


if __name__ == "__main__":
    mglw.run_window_config(App)
