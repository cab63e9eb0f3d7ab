"""Run by test_viewer.py under xvfb-run: drives the real viewer and prints JSON facts."""
import json
import sys
import time
from pathlib import Path

import glfw
import trimesh

from lsao_gl.viewer.app import Viewer

out = Path(sys.argv[1])
facts = {}
v = Viewer(None, (320, 200), visible=True, screenshot_dir=out)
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
facts["screenshots"] = [str(p) for p in v.screenshot()]
bad = out / "bad.obj"
bad.write_text("v 0 0 0\nf 1 2 3\n")
facts["bad_open"] = v.open(bad)
facts["message"] = v.message
good = out / "box.obj"
trimesh.creation.box().export(str(good))
v._on_drop(v.window, [str(good)])
facts["good_open_scene"] = v.scene_name
v.frame()
for _ in range(30):               # let window-system events settle
    v.poll(0.01)
frames, cpu, start = v.frames_drawn, time.process_time(), time.perf_counter()
while time.perf_counter() - start < 1.0:
    v.poll(0.1)                   # idle: events only, nothing changed
facts["idle_frames"] = v.frames_drawn - frames
facts["idle_cpu_s"] = time.process_time() - cpu
v.close()
print("FACTS " + json.dumps(facts))
