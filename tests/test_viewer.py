"""Viewer smoke test: a real glfw window under xvfb-run (installed by .ci/run)."""
import json
import os
import shutil
import signal
import subprocess
import sys

import pytest

import lsao_gl

pytest.importorskip("glfw")


def _under_xvfb(script: str, *args) -> tuple:
    """Run a script of tests/ under xvfb-run; (its FACTS json, its stderr, its stdout)."""
    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed (apt-get install xvfb xauth)")
    path = os.path.join(os.path.dirname(__file__), script)
    run = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1024x768x24 -noreset", sys.executable, path, *args],
                         capture_output=True, text=True, timeout=300)
    lines = [line for line in run.stdout.splitlines() if line.startswith("FACTS ")]
    assert run.returncode == 0 and lines, run.stdout[-2000:] + run.stderr[-4000:]
    return json.loads(lines[0][6:]), run.stderr, run.stdout


def test_viewer_smoke(tmp_path):
    facts, stderr, stdout = _under_xvfb("viewer_smoke.py", str(tmp_path))
    assert facts["first_frame"] == 1
    assert facts["after_keys"] == 17                          # one frame per change, no more
    assert facts["settings"] == [12, "quadratic", "lit_no_ao", "paper", "largest",
                                 2 * lsao_gl.Settings().stack_capacity]   # ]: K 8 -> 12; M: cosine -> paper; .: doubled
    assert "radius" in facts["bad_setting"][0] and facts["bad_setting"][1]
    assert facts["refused_views"] == ["lit", True]     # a view the settings cannot show: a message
    # 7 bent normals, 8 multi-bounce, 9 specular occlusion (each asks the pass for its output), T thickness
    assert facts["lighting_views"] == [["bent_normals", True, False], ["multi_bounce", False, False],
                                       ["specular_occlusion", True, False], ["specular_occlusion", True, True]]
    assert facts["resized"] == [400, 260]
    box, texture = facts["overlay_after_resize"]
    # 8 pixels from the top-left corner, unscaled (clipped by the window's right edge) after the resize
    assert box == [8, 8, min(texture[0], 400 - 8), min(texture[1], 260 - 8)]
    assert facts["screenshot_linear_error"] < 0.0045          # EXR: the PNG's colour, linear
    assert facts["screenshot_codes_error"] > 0.05             # not the PNG's codes as floats
    assert all(os.path.getsize(p) > 0 for p in facts["screenshots"])
    # key C says where its files went, in the overlay and on the terminal, into --screenshot-dir
    # (made when missing); they used to land silently in the current folder
    shots = tmp_path.resolve() / "shots" / "deep"
    png, exr = facts["screenshots"]
    assert os.path.dirname(png) == str(shots) and png.endswith(".png") and exr == png[:-4] + ".exr"
    assert facts["screenshot_message"] == f"saved {png} and {os.path.basename(exr)}"
    assert f"lsao-view: saved {png} and {os.path.basename(exr)}\n" in stdout
    assert f"C saves into {shots} (--screenshot-dir)" in facts["help_lines"]
    refused, message = facts["screenshot_refused"]
    assert refused == [] and message.startswith("screenshot not saved in ") and "bad.obj" in message
    assert facts["bad_open"] is False and "bad.obj" in facts["message"]
    assert facts["good_open_scene"].endswith("box.obj")
    # a failed load on the terminal too, not in the overlay only; a load's warnings likewise
    assert f"lsao-view: error: {facts['message']}\n" in stderr
    assert facts["warned_open"][0] and "gone.mtl not found" in facts["warned_open"][1]
    assert "lsao-view: warning: " in stderr and "gone.mtl not found" in stderr
    strength_up, strength_back, ground_added, ground_removed, radius_ratio = facts["keys_21"]
    assert strength_up == 1.25 and strength_back == 1.0        # ' and ;
    assert ground_added == 2 and ground_removed == 0           # B: two triangles under the model, and away again
    assert radius_ratio != 1.0 and radius_ratio > 0            # V: the radius the zoomed-in view suggests
    first, accumulated, drawn, status = facts["accumulation"]
    assert first == 1 and accumulated == 4 and drawn == 3      # a still view: 4 frames of AO here, then no more
    assert "frame 4/4" in status                               # the overlay counts them
    assert facts["accumulation_restart"] == 1                  # a change starts again
    assert facts["idle_frames"] == 0                          # on demand: nothing drawn while idle
    assert facts["idle_cpu_s"] < 0.2                          # and next to no CPU (measured ~0.01 s)


def test_signals_close_the_viewer_cleanly():
    facts, stderr, _ = _under_xvfb("viewer_signals.py")
    for name in ("SIGINT", "SIGTERM"):
        status, seconds = facts[name]
        assert status == 128 + getattr(signal, name)          # 130, 143: as shells report a signal
        assert seconds < 2.0                                  # while idle in wait_events, at once
    low = lsao_gl.Settings.preset("low")
    assert facts["preset_low"] == [low.directions, low.line_spacing, low.sample_spacing, low.stack_capacity]
    assert facts["handlers_restored"] and "Traceback" not in stderr and "Exception ignored" not in stderr, (facts, stderr)


def test_viewer_arguments_fail_in_one_line(tmp_path):
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    for argv, words in ((["--size", "-5x10"], "argument --size: width and height must be 1..8192"),
                        (["--preset", "quick"], "argument --preset: invalid choice"),
                        (["--screenshot-dir", str(a_file / "shots")],
                         f"--screenshot-dir {a_file / 'shots'}: {a_file} is a file, not a folder")):
        run = subprocess.run([sys.executable, "-m", "lsao_gl.viewer.app", *argv], capture_output=True, text=True,
                             timeout=60)
        assert run.returncode == 2 and run.stderr.count("\n") == 1 and words in run.stderr, run.stderr


def _without_display() -> dict:
    """The environment with no display: lsao-view must answer before it opens a window (where it
    used to open one on the courtyard, or, with no display, fail saying only that glfw could not)."""
    return {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def test_a_scene_that_cannot_be_loaded_at_start_exits_2(tmp_path):
    broken = tmp_path / "broken.obj"
    broken.write_text("v 0 0 0\nf 1 2 3\n")
    for path, words in (("/nonexistent.obj", "no such file"), (str(broken), "malformed")):
        run = subprocess.run([sys.executable, "-m", "lsao_gl.viewer.app", path], capture_output=True, text=True,
                             timeout=60, env=_without_display())
        assert run.returncode == 2 and run.stdout == "" and run.stderr.count("\n") == 1, run.stderr
        assert run.stderr.startswith(f"lsao-view: error: {path}: ") and words in run.stderr, run.stderr


def test_viewer_help_is_plain_text():
    run = subprocess.run([sys.executable, "-m", "lsao_gl.viewer.app", "--help"], capture_output=True, text=True,
                         timeout=60, env=_without_display())
    assert run.returncode == 0 and run.stderr == ""
    assert "`" not in run.stdout and "lsao-view" in run.stdout           # it showed ``lsao-view``
    assert "--screenshot-dir DIR" in run.stdout and "Esc  quit" in run.stdout     # the options, the keys
    assert max(len(line) for line in run.stdout.splitlines()) <= 80
