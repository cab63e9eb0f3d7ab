"""``lsao-view``: an interactive glfw viewer for OBJ/glTF scenes with LSAO.

Mouse: left drag orbits, right or middle drag pans, wheel zooms. Drop a file on the window
to open it. The keys (``HELP``) are shown from the start; H hides and shows them. Frames are
drawn on demand: while the view is still the viewer accumulates ACCUMULATE_FRAMES (64) frames of
AO (the pass's direction sets turn per frame, the mean converges; the overlay counts them),
then sleeps in ``glfw.wait_events`` and runs no pass at all; any change starts again. SIGINT (Ctrl-C) and SIGTERM close the window: at once while idle, after the
frame being drawn otherwise.
"""
from __future__ import annotations

import argparse
import math
import signal
import socket
import sys
import textwrap
import threading
import time
from pathlib import Path

import moderngl
import numpy as np

from lsao_gl import suggest_radius
from lsao_gl.cli import OneLineParser, with_negative_values
from lsao_gl.extras import install_hint
from lsao_gl.render.cli import folder_problem, size_argument
from lsao_gl.render.image_io import save_image
from lsao_gl.render.renderer import COLOUR_MODES, MODES, Renderer, stages_for
from lsao_gl.render import Camera, SceneError, courtyard, load_scene

from lsao_gl.settings import MAX_DIRECTIONS, MAX_STRENGTH, PRESETS, SETTING_CHOICES, Settings

from .overlay import TextOverlay

DIRECTIONS = tuple(k for k in (4, 8, 12, 16, 24, 32, 48, 64) if k <= MAX_DIRECTIONS)
HELP = [
    "1-9 display mode (lit, lit without AO, AO, depth, normals, split, bent normals, multi-bounce, "
    "specular occlusion)   A  AO on/off",
    "T  thickness prior (off, 0.25 R, 0.5 R, 1 R)   ; '  strength (V^p)",
    "[ ]  directions   - =  radius   V  radius from the view   F  falloff   N  normals   G  guard band   P  perspective/ortho",
    f"M  estimator ({', '.join(SETTING_CHOICES['estimator'])})   "
    f"O  occluders ({', '.join(SETTING_CHOICES['occluders'])})   , .  stack capacity",
    "B  ground under the model   Tab  orbit/fly (fly: W A S D Q E)   R  reset camera   C  screenshot (PNG + EXR)   H  hide/show these keys   Esc  quit",
]



def _next_choice(field: str, current: str) -> str:
    choices = SETTING_CHOICES[field]
    return choices[(choices.index(current) + 1) % len(choices)]

THICKNESS_STEPS = (0.25, 0.5, 1.0)   # x radius; then back to off (inf)


def _next_thickness(s: Settings) -> float:
    """The T key's cycle: off, then THICKNESS_STEPS of the radius, then off again."""
    steps = [f * s.radius for f in THICKNESS_STEPS]
    later = [t for t in steps if t > s.thickness * (1 + 1e-6)] if s.has_thickness else steps
    return later[0] if later else float("inf")


ACCUMULATE_FRAMES = 64   # frames of a still view averaged before the viewer goes idle
STRENGTH_STEP = 1.25   # the ; and ' keys scale the strength by this, within (0, MAX_STRENGTH]


def _next_strength(strength: float, up: bool) -> float:
    """The next strength on a geometric ladder through 1 (so 1, the default, is always met again)."""
    steps = round(math.log(strength, STRENGTH_STEP)) + (1 if up else -1)
    return min(MAX_STRENGTH, max(STRENGTH_STEP ** -12, STRENGTH_STEP ** steps))


class Viewer:
    """The window, its camera and renderer. ``frames_drawn`` counts frames actually drawn."""

    def __init__(self, scene_path=None, size=(1280, 720), visible: bool = True, screenshot_dir: Path = Path("."),
                 preset: str | None = None, ground: bool = False, accumulate_frames: int = ACCUMULATE_FRAMES) -> None:
        # The scene first, before any window: one that cannot be loaded at start raises
        # SceneError (lsao-view exits 2 in one line) instead of a window showing something else.
        if scene_path is not None:
            scene, name = load_scene(scene_path), str(scene_path)
        else:
            scene, name = courtyard(), "courtyard (built in)"
        try:
            import glfw
        except ImportError:
            raise RuntimeError(f"lsao-view needs glfw: {install_hint('viewer')}") from None

        self.glfw = glfw
        if not glfw.init():
            raise RuntimeError("glfw could not initialise (no display? try xvfb-run)")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.VISIBLE, visible)
        self.window = glfw.create_window(size[0], size[1], "lsao-view", None, None)
        if not self.window:
            glfw.terminate()
            raise RuntimeError("could not open an OpenGL 4.3 core window")
        glfw.make_context_current(self.window)
        glfw.swap_interval(1)
        self.ctx = moderngl.create_context(require=430)
        self.screenshot_dir = Path(screenshot_dir)
        self.message, self.message_colour = "", (255, 255, 255)
        self.mode, self.show_help, self.fly = "lit", True, False
        self.frames_drawn, self.screenshots = 0, []
        self.accumulated = 0      # frames of the current still view in the shown AO
        self.accumulate_frames = accumulate_frames
        self._drag, self._last_cursor = None, (0.0, 0.0)
        self._warn(scene)
        self.scene_name, self.scene, self.ground = name, scene, ground
        scene = self.shown_scene()
        size = self.framebuffer_size()
        self.camera = Camera.for_scene(scene, size[0] / max(size[1], 1))
        base = Settings.preset(preset) if preset else Settings()
        self.renderer = Renderer(self.ctx, scene, size, settings=base.replace(radius=scene.default_radius,
                                                                               guard_band=max(8, size[1] // 10)))
        self.renderer.profile = True
        self.overlay = TextOverlay(self.ctx)
        self.dirty = True
        for setter, fn in ((glfw.set_key_callback, self._on_key), (glfw.set_mouse_button_callback, self._on_button),
                           (glfw.set_cursor_pos_callback, self._on_cursor), (glfw.set_scroll_callback, self._on_scroll),
                           (glfw.set_framebuffer_size_callback, self._on_resize), (glfw.set_drop_callback, self._on_drop),
                           (glfw.set_window_refresh_callback, lambda w: self.invalidate())):
            setter(self.window, fn)

    # ---- state -------------------------------------------------------------------------------

    def _framed(self, scene) -> Camera:
        """A camera fitting ``scene`` into the window, keeping the projection kind."""
        w, h = self.framebuffer_size()
        return Camera.for_scene(scene, w / h, orthographic=self.camera.orthographic)

    def shown_scene(self):
        """The scene as drawn: the loaded one, on a ground when :attr:`ground` is set."""
        return self.scene.with_ground() if self.ground else self.scene

    def toggle_ground(self) -> None:
        """Add or take away the ground; the camera stays, its depth range follows the scene."""
        self.ground = not self.ground
        shown = self.shown_scene()
        self.renderer.set_scene(shown)
        self.camera.bounds = shown.bounds

    def framebuffer_size(self) -> tuple:
        w, h = self.glfw.get_framebuffer_size(self.window)
        return max(w, 1), max(h, 1)

    @property
    def converging(self) -> bool:
        """Whether the still view's AO is still accumulating (more frames will be drawn)."""
        return self.accumulated < self.accumulate_frames and stages_for(self.mode, self.renderer.use_normals).ao

    def invalidate(self) -> None:
        self.dirty = True

    def _say(self, text: str, error: bool = False, warning: bool = False, terminal: bool = False) -> None:
        """Show ``text`` in the overlay; errors and warnings also go to the terminal (the overlay
        may be hidden, or the window never seen), other news when ``terminal`` is set."""
        if error or warning:
            print(f"lsao-view: {'error' if error else 'warning'}: {text}", file=sys.stderr, flush=True)
        elif terminal:
            print(f"lsao-view: {text}", flush=True)
        colour = (255, 110, 90) if error else (255, 200, 90) if warning else (160, 230, 160)
        self.message, self.message_colour = text, colour
        self.dirty = True

    def _warn(self, scene) -> None:
        for line in scene.warnings:
            self._say(line, warning=True)

    def open(self, path) -> bool:
        """Load another scene; a bad file leaves the current one and shows why."""
        try:
            scene = load_scene(path)
        except SceneError as exc:
            self._say(str(exc), error=True)
            return False
        self.scene, self.scene_name = scene, str(path)
        shown = self.shown_scene()
        self.renderer.set_scene(shown)
        self.renderer.update(radius=shown.default_radius)
        self.camera = self._framed(shown)
        self._say(f"opened {path} ({scene.triangle_count} triangles)")
        self._warn(scene)
        return True

    def set(self, **settings) -> None:
        """Change pass settings (validated; a bad value becomes a message, not a crash)."""
        try:
            self.renderer.update(**settings)
        except (ValueError, TypeError) as exc:
            self._say(str(exc), error=True)
        self.dirty = True

    def radius_from_view(self) -> None:
        """Set the radius that :func:`lsao_gl.suggest_radius` proposes for what the view shows
        now (6 % of the visible surface's box), e.g. after zooming in on a detail."""
        r = self.renderer
        w, h = r.size
        r.render(self.camera, "depth")
        depth = r.gbuffer.depth
        depth = np.frombuffer(depth.read(), np.float32).reshape(depth.size[1], depth.size[0])
        try:
            radius = suggest_radius(depth, r.gbuffer.projection(self.camera.projection(w / h)))
        except ValueError as exc:        # nothing in view
            self._say(str(exc), error=True)
            return
        self.set(radius=radius)
        self._say(f"radius {radius:.3g} from the view")

    def screenshot(self) -> list:
        """Write the current view as PNG and EXR into :attr:`screenshot_dir` (made if missing),
        rendered again into the renderer's float target: the EXR holds linear radiance (and the
        float AO), the PNG the same image sRGB-encoded (debug views: their values as they are).
        Says where they went, in the overlay and on the terminal (they used to land silently in
        the current folder); a folder that cannot be written is a message, not a crash. Returns
        the paths written ([] on failure)."""
        folder = self.screenshot_dir.resolve()
        stem = folder / f"lsao_{time.strftime('%Y%m%d_%H%M%S')}_{len(self.screenshots)}"
        self.renderer.render(self.camera, self.mode, frame=self.accumulated)   # one more frame of the mean
        self.accumulated += 1
        image = self.renderer.read()
        channels = {"image": image, "R": image[..., 0], "G": image[..., 1], "B": image[..., 2]}
        if self.renderer.last_stages.ao:
            mean = self.renderer.accumulation
            channels["AO"] = np.frombuffer(mean.mean.read(), np.float32).reshape(mean.size[1], mean.size[0]).copy()
        paths = [stem.with_suffix(".png"), stem.with_suffix(".exr")]
        try:
            folder.mkdir(parents=True, exist_ok=True)
            for path in paths:
                save_image(path, channels, srgb=self.mode in COLOUR_MODES)
        except OSError as exc:
            self._say(f"screenshot not saved in {folder}: {exc.strerror or exc}", error=True)
            return []
        self.screenshots += paths
        self._say(f"saved {paths[0]} and {paths[1].name}", terminal=True)
        return paths

    # ---- drawing -----------------------------------------------------------------------------

    def _status(self) -> list:
        s, r = self.renderer.settings, self.renderer
        lines = [f"{self.scene_name}   mode {self.mode}   {'ortho' if self.camera.orthographic else 'perspective'}"
                 f"   {'fly' if self.fly else 'orbit'}   frame {self.accumulated}/{self.accumulate_frames}",
                 f"K {s.directions}   radius {s.radius:.3g}   {s.falloff}   {s.estimator}/{s.occluders} "
                 f"(capacity {s.stack_capacity})   strength {s.strength:.3g}   normals {'G-buffer' if r.use_normals else 'from depth'}"
                 f"   guard band {s.guard_band}   thickness "
                 + (f"{s.thickness:.3g} {s.thickness_mode}" if s.has_thickness else "off"),
                 "ms (" + ("GPU timer queries" if r.timer == "gpu" else "CPU clock, software GL") + "): "
                 + "  ".join(f"{k} {v:.1f}" for k, v in r.timings.items())]
        colours = [(255, 255, 255)] * 3
        if self.show_help:
            lines += HELP + [f"C saves into {self.screenshot_dir.resolve()} (--screenshot-dir)"]
            colours += [(200, 200, 200)] * (len(HELP) + 1)
        if self.message:
            lines.append(self.message)
            colours.append(self.message_colour)
        return lines, colours

    def draw(self) -> None:
        """Render the scene and the overlay into the window's back buffer, at its current size."""
        size = self.framebuffer_size()
        self.renderer.resize(size)
        screen = self.ctx.screen
        try:
            self.renderer.render(self.camera, self.mode, target=screen, viewport=(0, 0, *size), frame=self.accumulated)
        except ValueError as exc:          # a mode the settings cannot show: say why, show lit
            self._say(f"{self.mode}: {exc}", error=True)
            self.mode, self.accumulated = "lit", 0
            self.renderer.render(self.camera, self.mode, target=screen, viewport=(0, 0, *size), frame=0)
        self.accumulated += 1
        self.overlay.set_lines(*self._status())
        screen.use()
        screen.viewport = (0, 0, *size)     # the overlay's placement is in pixels of this size
        self.overlay.draw(size)

    def frame(self) -> bool:
        """Draw if anything changed (the accumulation starts again) or the still view is still
        accumulating; returns whether a frame was drawn."""
        if self.dirty:
            self.dirty, self.accumulated = False, 0
        elif not self.converging:
            return False
        self.draw()
        self.glfw.swap_buffers(self.window)
        self.frames_drawn += 1
        return True

    def poll(self, timeout: float = 0.0) -> None:
        """Handle events (waiting up to ``timeout`` s for one), then draw if needed."""
        if timeout > 0:
            self.glfw.wait_events_timeout(timeout)
        else:
            self.glfw.poll_events()
        self.frame()

    def run(self) -> int:
        """Draw until the window closes (Esc, the close button, SIGINT or SIGTERM). Returns 0, or
        128 + the signal's number when a signal closed it (130 for Ctrl-C), as shells do."""
        with _CloseOnSignals(self.glfw, self.window) as signals:
            self.frame()
            while not self.glfw.window_should_close(self.window):
                if self.converging:
                    self.glfw.poll_events()   # the next frame of the still view's mean
                else:
                    self.glfw.wait_events()   # sleeps until input: no work while idle
                self.frame()
        return 128 + signals.received if signals.received else 0

    def close(self) -> None:
        self.overlay.release()
        self.renderer.release()
        self.glfw.destroy_window(self.window)
        self.glfw.terminate()

    # ---- input -------------------------------------------------------------------------------

    def _on_key(self, window, key, scancode, action, mods) -> None:
        glfw = self.glfw
        if action not in (glfw.PRESS, glfw.REPEAT):
            return
        s = self.renderer.settings
        if key == glfw.KEY_ESCAPE:
            glfw.set_window_should_close(window, True)
        elif glfw.KEY_1 <= key <= glfw.KEY_9 and key - glfw.KEY_1 < len(MODES):
            self.mode = MODES[key - glfw.KEY_1]
        elif key == glfw.KEY_T:
            self.set(thickness=_next_thickness(s))
        elif key == glfw.KEY_A and not self.fly:
            self.mode = "lit_no_ao" if self.mode == "lit" else "lit"
        elif key == glfw.KEY_LEFT_BRACKET or key == glfw.KEY_RIGHT_BRACKET:
            i = DIRECTIONS.index(s.directions) if s.directions in DIRECTIONS else 3
            i = max(0, min(len(DIRECTIONS) - 1, i + (1 if key == glfw.KEY_RIGHT_BRACKET else -1)))
            self.set(directions=DIRECTIONS[i])
        elif key in (glfw.KEY_MINUS, glfw.KEY_EQUAL):
            self.set(radius=s.radius * (1.25 if key == glfw.KEY_EQUAL else 0.8))
        elif key in (glfw.KEY_SEMICOLON, glfw.KEY_APOSTROPHE):
            self.set(strength=_next_strength(s.strength, up=key == glfw.KEY_APOSTROPHE))
        elif key == glfw.KEY_V:
            self.radius_from_view()
        elif key == glfw.KEY_M:
            self.set(estimator=_next_choice("estimator", s.estimator))
        elif key == glfw.KEY_O:
            self.set(occluders=_next_choice("occluders", s.occluders))
        elif key == glfw.KEY_PERIOD:
            self.set(stack_capacity=min(64, s.stack_capacity * 2))
        elif key == glfw.KEY_COMMA:
            self.set(stack_capacity=max(2, s.stack_capacity // 2))
        elif key == glfw.KEY_F:
            self.set(falloff=_next_choice("falloff", s.falloff))
        elif key == glfw.KEY_N:
            self.renderer.update(use_normals=not self.renderer.use_normals)
        elif key == glfw.KEY_G:
            self.set(guard_band=0 if s.guard_band else max(8, self.framebuffer_size()[1] // 10))
        elif key == glfw.KEY_B:
            self.toggle_ground()
        elif key == glfw.KEY_P:
            self.camera.orthographic = not self.camera.orthographic
        elif key == glfw.KEY_TAB:
            self.fly = not self.fly
        elif key == glfw.KEY_R:
            self.camera = self._framed(self.renderer.buffers.scene)
        elif key == glfw.KEY_C:
            self.screenshot()
        elif key == glfw.KEY_H:
            self.show_help = not self.show_help
        elif self.fly and key in (glfw.KEY_W, glfw.KEY_S, glfw.KEY_A, glfw.KEY_D, glfw.KEY_Q, glfw.KEY_E):
            step = 0.05
            moves = {glfw.KEY_W: (step, 0, 0), glfw.KEY_S: (-step, 0, 0), glfw.KEY_D: (0, step, 0),
                     glfw.KEY_A: (0, -step, 0), glfw.KEY_E: (0, 0, step), glfw.KEY_Q: (0, 0, -step)}
            self.camera.fly(*moves[key])
        else:
            return
        self.dirty = True

    def _on_button(self, window, button, action, mods) -> None:
        glfw = self.glfw
        if action == glfw.PRESS:
            self._drag = "orbit" if button == glfw.MOUSE_BUTTON_LEFT else "pan"
            self._last_cursor = glfw.get_cursor_pos(window)
        elif action == glfw.RELEASE:
            self._drag = None

    def _on_cursor(self, window, x, y) -> None:
        if self._drag is None:
            return
        lx, ly = self._last_cursor
        self._last_cursor = (x, y)
        h = self.glfw.get_window_size(window)[1] or 1
        if self._drag == "orbit":
            self.camera.orbit(-(x - lx) * 0.3, (y - ly) * 0.3)
        else:
            self.camera.pan((x - lx) / h, -(y - ly) / h)
        self.dirty = True

    def _on_scroll(self, window, dx, dy) -> None:
        self.camera.zoom(0.9 ** dy)
        self.dirty = True

    def _on_resize(self, window, width, height) -> None:
        self.dirty = True

    def _on_drop(self, window, paths) -> None:
        if paths:
            self.open(paths[0])


class _CloseOnSignals:
    """SIGINT and SIGTERM close the window instead of raising inside a glfw callback.

    While idle the main thread sleeps in glfw.wait_events (in C), where Python cannot run a
    signal handler. The interpreter's C handler writes each signal to a wakeup socket; a helper
    thread waiting on it posts an empty glfw event, wait_events returns, and the Python handler
    asks the window to close. Handlers and the wakeup descriptor are restored on exit."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, glfw, window) -> None:
        self.glfw, self.window = glfw, window
        self.received = 0

    def _handle(self, signum, frame) -> None:
        self.received = signum
        self.glfw.set_window_should_close(self.window, True)

    def _wake(self) -> None:
        while True:
            try:
                data = self._reader.recv(16)
            except OSError:
                return
            if not data:
                return
            self.glfw.post_empty_event()

    def __enter__(self) -> "_CloseOnSignals":
        self._reader, self._writer = socket.socketpair()
        self._writer.setblocking(False)
        self._old_fd = signal.set_wakeup_fd(self._writer.fileno(), warn_on_full_buffer=False)
        self._old_handlers = {s: signal.signal(s, self._handle) for s in self.SIGNALS}
        self._thread = threading.Thread(target=self._wake, name="lsao-view signals", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._old_handlers.items():
            signal.signal(s, handler)
        signal.set_wakeup_fd(self._old_fd)
        self._writer.shutdown(socket.SHUT_RDWR)   # ends the helper's recv
        self._thread.join(timeout=5)
        self._writer.close()
        self._reader.close()


# lsao-view --help: plain text (the module's docstring is reST: ``lsao-view`` showed as is),
# wrapped here because the key list keeps its lines (RawDescriptionHelpFormatter)
DESCRIPTION = textwrap.fill("An interactive viewer of OBJ, glTF/GLB, PLY and STL scenes with LSAO, in a glfw window. "
                            "Frames are drawn on demand; a still view accumulates frames of AO, then the viewer "
                            "sleeps.", 79)
EPILOG = "\n".join([textwrap.fill("mouse: left drag orbits, right or middle drag pans, the wheel zooms; drop a file on "
                                  "the window to open it (one that fails to load keeps the current scene)", 79,
                                  subsequent_indent="  "), "keys:"]
                   + [textwrap.fill(line, 79, initial_indent="  ", subsequent_indent="    ") for line in HELP])


def arguments(argv=None) -> argparse.Namespace:
    """lsao-view's arguments, each checked: a bad one exits with status 2 in one line."""
    parser = OneLineParser(prog="lsao-view", description=DESCRIPTION, epilog=EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scene", nargs="?", help="OBJ/glTF/GLB/PLY/STL file (default: the built-in courtyard)")
    parser.add_argument("--size", type=size_argument, default=(1280, 720), help="window size WxH (default 1280x720)")
    parser.add_argument("--preset", choices=list(PRESETS), default=None,
                        help="start from lsao_gl.PRESETS[NAME] (default: the Settings defaults)")
    parser.add_argument("--ground", action="store_true", help="start with a ground under the model (key B)")
    parser.add_argument("--screenshot-dir", type=Path, default=Path("."), metavar="DIR",
                        help="where key C saves its PNG and EXR (made if missing; default: the current folder)")
    args = parser.parse_args(with_negative_values(sys.argv[1:] if argv is None else argv))
    problem = folder_problem(args.screenshot_dir)
    if problem:
        parser.error(f"--screenshot-dir {args.screenshot_dir}: {problem}")
    return args


def main(argv=None) -> int:
    args = arguments(argv)
    try:
        viewer = Viewer(args.scene, args.size, preset=args.preset, ground=args.ground,
                        screenshot_dir=args.screenshot_dir)
    except (ValueError, RuntimeError) as exc:      # SceneError is a ValueError
        print(f"lsao-view: error: {exc}", file=sys.stderr)
        return 2
    try:
        return viewer.run()
    finally:
        viewer.close()


if __name__ == "__main__":
    sys.exit(main())
