"""The drop-in examples run, write only what they are told to, follow a window resize, and their
AO only ever darkens; the moderngl-window effect follows its window."""
import json
import os
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

import lsao_gl
from lsao_gl.moderngl_window import AOEffect

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples")
sys.path.insert(0, EXAMPLES)


def test_minimal_app_gains_ao(tmp_path, ctx):
    import minimal_app
    with_ao = minimal_app.main(str(tmp_path / "ao.png"), use_ao=True, size=(160, 100)).astype(int)
    without = minimal_app.main(None, use_ao=False, size=(160, 100)).astype(int)
    diff = without - with_ao
    assert diff.min() >= -1                  # AO never brightens (up to rounding)
    assert (diff > 8).sum() > 50             # and visibly darkens contacts and creases
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ao.png"]


def test_minimal_app_without_an_output_writes_nothing(tmp_path):
    run = subprocess.run([sys.executable, os.path.join(EXAMPLES, "minimal_app.py")], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode != 0 and "usage:" in run.stderr and list(tmp_path.iterdir()) == []


def test_moderngl_window_app_runs_headless_and_writes_nothing(tmp_path):
    pytest.importorskip("moderngl_window")
    run = subprocess.run([sys.executable, os.path.join(EXAMPLES, "moderngl_window_app.py"), "--window", "headless",
                          "--backend", "egl", "--frames", "2", "--size", "160x100"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    assert list(tmp_path.iterdir()) == []


def test_moderngl_window_app_saves_its_last_frame(tmp_path):
    # The README's moderngl-window command wrote nothing and had no way to: --out saves the last
    # of --frames frames (as pyglet_app.py's --out does).
    pytest.importorskip("moderngl_window")
    command = [sys.executable, os.path.join(EXAMPLES, "moderngl_window_app.py"), "--window", "headless", "--backend",
               "egl", "--size", "160x100"]
    run = subprocess.run([*command, "--frames", "2", "--out", "frame.png"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frame.png"]
    image = np.asarray(Image.open(tmp_path / "frame.png")).astype(int)
    assert image.shape == (100, 160, 3)
    sky = np.array([153, 178, 204])                      # the app's clear colour (0.6, 0.7, 0.8)
    assert (np.abs(image[0] - sky).max(axis=-1) <= 1).all()          # the top row is sky: right way up
    assert (np.abs(image - sky).max(axis=-1) > 8).mean() > 0.3       # and the scene fills the lower part
    no_frames = subprocess.run([*command, "--out", "frame2.png"], cwd=tmp_path, capture_output=True, text=True,
                               timeout=120)
    assert no_frames.returncode != 0 and "--out saves the last frame: give --frames N" in no_frames.stderr
    assert not (tmp_path / "frame2.png").exists()


def test_moderngl_window_app_follows_a_resize(tmp_path):
    pytest.importorskip("moderngl_window")
    script = os.path.join(os.path.dirname(__file__), "mglw_resize.py")
    run = subprocess.run([sys.executable, script], cwd=tmp_path, capture_output=True, text=True, timeout=180)
    lines = [line for line in run.stdout.splitlines() if line.startswith("FACTS ")]
    assert run.returncode == 0 and lines, run.stderr[-3000:]
    facts = json.loads(lines[0][6:])
    assert facts["visibility_size"] == [240, 150] and facts["depth_size"] == [240, 150]
    assert facts["resized_vs_fresh_max_diff"] <= 1            # as if started at the new size: no ghosts
    assert facts["ao_in_upper_right_quarter"] > 100 and facts["ao_in_lower_left_quarter"] > 100
    assert list(tmp_path.iterdir()) == []


def _depth_of_a_tilted_plane(ctx, effect, projection):
    program = ctx.program(vertex_shader="""#version 430
        uniform mat4 u_mvp; in vec3 in_position;
        void main() { gl_Position = u_mvp * vec4(in_position, 1.0); }""",
                          fragment_shader="#version 430\nvoid main() {}")
    quad = np.array([[-20, -1, 0], [20, -1, 0], [-20, -1, -40], [20, -1, -40], [-20, 3, -6], [20, 3, -6]], "f4")
    faces = np.array([0, 1, 2, 1, 3, 2, 2, 3, 4, 3, 5, 4], "i4")
    vbo, ibo = ctx.buffer(quad.tobytes()), ctx.buffer(faces.tobytes())
    vao = ctx.vertex_array(program, [(vbo, "3f", "in_position")], ibo)
    program["u_mvp"].write(np.asarray(effect.depth_projection(projection), "f4").T.tobytes())
    ctx.enable(ctx.DEPTH_TEST)
    with effect.depth_pass():
        vao.render()
    ctx.disable(ctx.DEPTH_TEST)
    for obj in (vao, ibo, vbo, program):
        obj.release()


def test_effect_follows_its_window_and_keeps_the_app_state(ctx):
    from lsao_gl.glstate import kept_framebuffer
    app_target = ctx.framebuffer([ctx.texture((20, 10), 4)])
    with kept_framebuffer(ctx):          # the test's own binding and viewport go back afterwards
        _effect_in_a_window(ctx, app_target)
    app_target.color_attachments[0].release()
    app_target.release()


def _effect_in_a_window(ctx, app_target):
    window = SimpleNamespace(ctx=ctx, buffer_size=(64, 40))
    projection = lsao_gl.perspective(60, 64 / 40, 0.5, 100)
    app_target.use()
    ctx.viewport = (1, 2, 3, 4)
    with AOEffect(window, radius=1.0, guard_band=4, resolution=1.0, dense_occluders=True) as effect:   # as measured
        assert effect.depth.size == (72, 48) and effect.visibility.size == (64, 40)
        _depth_of_a_tilted_plane(ctx, effect, projection)
        assert ctx.fbo is app_target and ctx.viewport == (1, 2, 3, 4)      # the app's framebuffer and viewport
        v = np.frombuffer(effect.run(projection).read(), np.float32).reshape(40, 64)
        assert v.min() < 0.95 and v.max() <= 1.0                           # the crease is occluded (0.91 at 64x40)
        window.buffer_size = (96, 50)                                      # the window grew
        with pytest.raises(RuntimeError, match="resized"):
            effect.run(projection)                                        # the old depth does not fit
        projection = lsao_gl.perspective(60, 96 / 50, 0.5, 100)
        _depth_of_a_tilted_plane(ctx, effect, projection)
        assert effect.depth.size == (104, 58)
        v = np.frombuffer(effect.run(projection).read(), np.float32).reshape(50, 96)
        fresh = AOEffect(window, radius=1.0, guard_band=4, resolution=1.0, dense_occluders=True)
        _depth_of_a_tilted_plane(ctx, fresh, projection)
        same = np.frombuffer(fresh.run(projection).read(), np.float32).reshape(50, 96)
        fresh.release()
        assert np.array_equal(v, same)                                     # as if made at that size
    assert effect.ao is None and effect.depth is None                      # released


def test_readme_python_runs(tmp_path, ctx):
    # Every Python block of the README runs as written (in a fresh interpreter, headless).
    import re
    readme = open(os.path.join(os.path.dirname(__file__), "..", "README.md")).read()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert len(blocks) >= 2
    for block in blocks:
        run = subprocess.run([sys.executable, "-W", "error", "-c", block], cwd=tmp_path, capture_output=True,
                             text=True, timeout=120)
        assert run.returncode == 0, block + run.stderr
    assert run.stdout.startswith("(240, 320) ")               # the numpy example's shape, then its darkest V
    assert float(run.stdout.split()[-1]) < 0.9


def test_readme_example_commands_save_what_they_say(tmp_path):
    # The README's example commands, as written (with this interpreter, in a fresh folder: out/
    # is not there yet), save the image they name. The moderngl-window and pyglet ones used to
    # write nothing and say nothing of how to; minimal_app.py failed without an out/ folder.
    import re
    pytest.importorskip("moderngl_window")
    pytest.importorskip("pyglet")
    readme = open(os.path.join(os.path.dirname(__file__), "..", "README.md")).read()
    commands = [line.split("#")[0].split() for block in re.findall(r"```sh\n(.*?)```", readme, re.S)
                for line in block.splitlines() if line.startswith(".venv/bin/python examples/")]
    scripts = sorted(os.path.basename(c[1]) for c in commands)
    assert scripts == ["minimal_app.py", "moderngl_window_app.py", "pyglet_app.py"], commands
    for command in commands:
        args = command[2:]
        out = args[args.index("--out") + 1] if "--out" in args else args[0]
        small = [] if "--out" not in args else ["--size", "96x60"]          # minimal_app.py has a fixed size
        run = subprocess.run([sys.executable, os.path.join(EXAMPLES, os.path.basename(command[1])), *args, *small],
                             cwd=tmp_path, capture_output=True, text=True, timeout=180)
        assert run.returncode == 0, (command, run.stderr[-3000:])
        assert out.startswith("out/") and (tmp_path / out).exists(), (command, run.stderr[-2000:])
        image = np.asarray(Image.open(tmp_path / out))
        assert image.shape[2] == 3 and image.std() > 5 and (small == [] or image.shape == (60, 96, 3)), command
