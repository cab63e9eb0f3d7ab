"""The drop-in with pyglet 2: a pyglet window app (its own shaders, its own depth texture, pyrr
matrices) gains AO from lsao_gl; the lines marked `# + AO` are all it takes. The app draws into
its own framebuffer (pyglet's window depth cannot be sampled) and copies it to the window. The
radius is proposed once from the first frame's depth (lsao_gl.suggest_radius).

    python examples/pyglet_app.py                                   # a resizable window
    python examples/pyglet_app.py --headless --frames 3             # no display (pyglet on EGL)
    python examples/pyglet_app.py --headless --frames 1 --out f.png # and save the last frame

It writes no files unless given --out.
"""
import argparse
import math
import sys
from pathlib import Path

import moderngl
import numpy as np
import pyrr
from PIL import Image

import lsao_gl  # + AO
from minimal_app import FRAGMENT, VERTEX, scene_mesh


def arguments(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--headless", action="store_true", help="no window system: pyglet's headless EGL backend")
    p.add_argument("--frames", type=int, default=0, help="close after this many frames (0: run until closed)")
    p.add_argument("--size", default="640x400", help="window size WxH (default 640x400)")
    p.add_argument("--out", help="save the last frame to this PNG (needs --frames)")
    p.add_argument("--no-ao", action="store_true", help="the app as it was before")
    args = p.parse_args(argv)
    try:
        args.size = tuple(int(v) for v in args.size.lower().split("x"))
        assert len(args.size) == 2 and min(args.size) > 0
    except (ValueError, AssertionError):
        p.error(f"--size: expected WxH such as 640x400, got {args.size!r}")
    if args.out and args.frames <= 0:     # it was ignored without a word: there is no last frame
        p.error("--out saves the last frame: give --frames N too")
    return args


def make_app(args):
    import pyglet
    pyglet.options["headless"] = args.headless      # before pyglet.window is imported
    import pyglet.gl
    import pyglet.window

    class App(pyglet.window.Window):
        def __init__(self):
            config = pyglet.gl.Config(major_version=4, minor_version=3, forward_compatible=True, depth_size=24,
                                      double_buffer=True)
            super().__init__(*args.size, caption="pyglet + lsao_gl", resizable=True, config=config,
                             visible=not args.headless)
            self.ctx = moderngl.create_context(require=430)   # pyglet's context, made current above
            mesh = scene_mesh()
            data = np.hstack([mesh.vertices, mesh.vertex_normals]).astype("f4")
            self.prog = self.ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
            self.vbo = self.ctx.buffer(data.tobytes())
            self.vao = self.ctx.vertex_array(self.prog, [(self.vbo, "3f 3f", "in_position", "in_normal")])
            self.fbo = self.colour = self.depth = None
            self.ao = None                                   # + AO: made on the first frame
            self.frame = 0
            self._targets()

        def _targets(self):
            size = self.get_framebuffer_size()
            if self.fbo is not None and self.fbo.size == size:
                return
            for obj in (self.fbo, self.colour, self.depth):
                if obj is not None:
                    obj.release()
            self.colour = self.ctx.texture(size, 4)
            self.depth = self.ctx.depth_texture(size)        # the app's own depth texture
            self.fbo = self.ctx.framebuffer([self.colour], self.depth)
            if self.ao is not None:
                self.ao.resize(size)                         # + AO

        def on_resize(self, width, height):
            self._targets()
            return pyglet.event.EVENT_HANDLED                # the app sets its own viewport

        def on_draw(self):
            w, h = self.fbo.size
            proj = pyrr.matrix44.create_perspective_projection(50.0, w / h, 0.5, 30.0, dtype="f4")
            angle = 0.005 * self.frame
            eye = (6.4 * math.sin(angle + 0.67), 3.5, 6.4 * math.cos(angle + 0.67))
            view = pyrr.matrix44.create_look_at(eye, (0.0, 0.3, 0.0), (0.0, 1.0, 0.0), dtype="f4")
            self.prog["mvp"].write(view @ proj)              # pyrr's row-vector order
            self.prog["model_view"].write(view)
            light = pyrr.vector.normalise(pyrr.matrix33.create_from_matrix44(view).T @ np.array([0.4, 1.0, 0.3]))
            self.prog["light"].value = tuple(light)
            self.fbo.use()
            self.ctx.enable(moderngl.DEPTH_TEST)
            self.fbo.clear(0.6, 0.7, 0.8, 1.0, depth=1.0)
            self.ctx.depth_func = "<"
            self.ctx.color_mask = False, False, False, False  # the depth pre-pass
            self.prog["use_ao"].value = 0
            self.vao.render()
            self.ctx.color_mask = True, True, True, True
            if not args.no_ao:
                if self.ao is None:                                                  # + AO
                    radius = lsao_gl.suggest_radius(self.depth, proj)                # + AO
                    self.ao = lsao_gl.LSAOPass(self.ctx, (w, h), radius=radius)      # + AO
                self.ao.run(self.depth, proj).use(1)                                 # + AO
                self.prog["ao"].value = 1                                            # + AO
                self.prog["use_ao"].value = 1
            self.fbo.use()
            self.ctx.depth_func = "<="
            self.vao.render()
            self.ctx.disable(moderngl.DEPTH_TEST)
            self.ctx.copy_framebuffer(self.ctx.detect_framebuffer(0), self.fbo)
            self.frame += 1

        def pixels(self) -> np.ndarray:
            w, h = self.fbo.size
            return np.frombuffer(self.colour.read(), np.uint8).reshape(h, w, 4)[::-1, :, :3]

        def on_close(self):
            if self.ao is not None:
                self.ao.release()                            # + AO
            for obj in (self.vao, self.vbo, self.prog, self.fbo, self.colour, self.depth):
                obj.release()
            super().on_close()

    return App()


def main(argv=None) -> int:
    args = arguments(sys.argv[1:] if argv is None else argv)
    app = make_app(args)
    import pyglet
    if args.frames == 0:
        pyglet.app.run()
        return 0
    for _ in range(args.frames):       # pyglet.app.run's loop, by hand, for a fixed number of frames
        app.switch_to()
        app.dispatch_events()
        app.on_draw()                  # (dispatch_event would queue it until the next dispatch_events)
        app.flip()
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)   # out/pyglet.png on a fresh clone
        Image.fromarray(app.pixels()).save(args.out)
    app.on_close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
