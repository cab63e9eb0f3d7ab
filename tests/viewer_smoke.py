"""Run by test_viewer.py under xvfb-run: drives the real viewer and prints JSON facts."""
import json
import sys
import time
from pathlib import Path

import glfw
import numpy as np
import trimesh

from lsao_gl.viewer.app import Viewer, arguments

out = Path(sys.argv[1])
facts = {}
args = arguments(["--screenshot-dir", str(out / "shots" / "deep")])     # not there yet: made by key C
v = Viewer(None, (320, 200), visible=True, screenshot_dir=args.screenshot_dir, accumulate_frames=4)   # 64 by default
facts["help_lines"] = v._status()[0]
v.frame()
facts["first_frame"] = v.frames_drawn
press = lambda key: v._on_key(v.window, key, 0, glfw.PRESS, 0)
for key in (glfw.KEY_3, glfw.KEY_RIGHT_BRACKET, glfw.KEY_EQUAL, glfw.KEY_F, glfw.KEY_N, glfw.KEY_P, glfw.KEY_G,
            glfw.KEY_6, glfw.KEY_TAB, glfw.KEY_W, glfw.KEY_TAB, glfw.KEY_1, glfw.KEY_A, glfw.KEY_M, glfw.KEY_O,
            glfw.KEY_PERIOD):
    press(key)
    v.frame()
facts["after_keys"] = v.frames_drawn
facts["settings"] = [v.renderer.settings.directions, v.renderer.settings.falloff, v.mode,
                     v.renderer.settings.estimator, v.renderer.settings.occluders, v.renderer.settings.stack_capacity]
# the lighting views and the thickness key; estimator paper / occluders largest refuse them
press(glfw.KEY_7)
v.frame()
press(glfw.KEY_T)
v.frame()
facts["refused_views"] = [v.mode, "cosine" in v.message or "stack" in v.message]
v.set(estimator="cosine", occluders="stack")
views = []
for key in (glfw.KEY_7, glfw.KEY_8, glfw.KEY_9, glfw.KEY_T):
    press(key)
    v.frame()
    views.append([v.mode, v.renderer.ao.bent_normals is not None, v.renderer.settings.has_thickness])
facts["lighting_views"] = views
press(glfw.KEY_1)
v.frame()
v.set(radius=-1.0)                # out of range: a message, settings unchanged
facts["bad_setting"] = [v.message, v.renderer.settings.radius > 0]
v._on_button(v.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
v._on_cursor(v.window, 40.0, 10.0)
v._on_button(v.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
v._on_scroll(v.window, 0, 1)
v.frame()
glfw.set_window_size(v.window, 400, 260)
for _ in range(20):
    v.poll(0.02)
facts["resized"] = list(v.renderer.size)


def overlay_box():
    """Where the overlay lands: the pixels it changes over the same frame drawn without it,
    as (left, top, width, height) in window pixels, next to the overlay texture's size."""
    w, h = v.framebuffer_size()
    v.draw()
    with_overlay = np.frombuffer(v.ctx.screen.read(viewport=(0, 0, w, h), components=3), np.uint8).reshape(h, w, 3)
    v.renderer.render(v.camera, v.mode, target=v.ctx.screen, viewport=(0, 0, w, h))
    without = np.frombuffer(v.ctx.screen.read(viewport=(0, 0, w, h), components=3), np.uint8).reshape(h, w, 3)
    rows, cols = np.nonzero(np.any(with_overlay != without, axis=-1))
    top = h - 1 - rows.max()                                  # GL rows are bottom-up
    return [int(cols.min()), int(top), int(cols.max() - cols.min() + 1), int(rows.max() - rows.min() + 1)], \
        list(v.overlay.texture.size)


v.mode = "lit_no_ao"             # no AO: the frame without the overlay is the same frame (nothing accumulates)
facts["overlay_after_resize"] = overlay_box()
v.mode = "lit"
press(glfw.KEY_C)
facts["screenshots"] = [str(p) for p in v.screenshots]
facts["screenshot_message"] = v.message
v.screenshot_dir = out / "bad.obj" / "below_a_file"     # cannot be made: a message, not a crash
(out / "bad.obj").write_text("v 0 0 0\nf 1 2 3\n")
facts["screenshot_refused"] = [v.screenshot(), v.message]
from lsao_gl.render.image_io import load_exr, load_png, srgb_decode  # noqa: E402
shot_exr, shot_png = load_exr(facts["screenshots"][1]), load_png(facts["screenshots"][0])
linear = np.stack([shot_exr[c] for c in "RGB"], -1)
facts["screenshot_linear_error"] = float(np.abs(srgb_decode(shot_png) - linear).max())
facts["screenshot_codes_error"] = float(np.abs(shot_png - linear).max())
bad = out / "bad.obj"
bad.write_text("v 0 0 0\nf 1 2 3\n")
facts["bad_open"] = v.open(bad)
facts["message"] = v.message
good = out / "box.obj"
trimesh.creation.box().export(str(good))
v._on_drop(v.window, [str(good)])
facts["good_open_scene"] = v.scene_name
no_library = out / "no_library.obj"
no_library.write_text("mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
facts["warned_open"] = [v.open(no_library), v.message]
v.frame()
# strength (; '), the ground (B), the radius from the view (V)
press(glfw.KEY_APOSTROPHE)
up = v.renderer.settings.strength
press(glfw.KEY_SEMICOLON)
triangles = v.renderer.buffers.scene.triangle_count
press(glfw.KEY_B)
grounded = v.renderer.buffers.scene.triangle_count
press(glfw.KEY_B)
radius = v.renderer.settings.radius
v.camera.zoom(0.5)
press(glfw.KEY_V)
facts["keys_21"] = [up, v.renderer.settings.strength, grounded - triangles,
                    v.renderer.buffers.scene.triangle_count - triangles, v.renderer.settings.radius / radius]
# accumulation: a still view converges over ACCUMULATE_FRAMES frames, then the viewer is idle
v.frame()
first = v.accumulated
start_frames = v.frames_drawn
for _ in range(2 * v.accumulate_frames):
    if not v.converging:
        break
    v.poll(0.0)
facts["accumulation"] = [first, v.accumulated, v.frames_drawn - start_frames, v._status()[0][0]]
v._on_scroll(v.window, 0, 1)      # any change starts again
v.frame()
facts["accumulation_restart"] = v.accumulated
while v.converging:
    v.poll(0.0)
for _ in range(30):               # let window-system events settle
    v.poll(0.01)
frames, cpu, start = v.frames_drawn, time.process_time(), time.perf_counter()
while time.perf_counter() - start < 1.0:
    v.poll(0.1)                   # idle: events only, nothing changed
facts["idle_frames"] = v.frames_drawn - frames
facts["idle_cpu_s"] = time.process_time() - cpu
v.close()
print("FACTS " + json.dumps(facts))
