"""Viewer smoke test: a real glfw window under xvfb-run (installed by .ci/run)."""
import json
import os
import shutil
import subprocess
import sys

import pytest

pytest.importorskip("glfw")


def test_viewer_smoke(tmp_path):
    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed (apt-get install xvfb xauth)")
    script = os.path.join(os.path.dirname(__file__), "viewer_smoke.py")
    run = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", sys.executable, script, str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    lines = [line for line in run.stdout.splitlines() if line.startswith("FACTS ")]
    assert run.returncode == 0 and lines, run.stdout[-2000:] + run.stderr[-4000:]
    facts = json.loads(lines[0][6:])
    assert facts["first_frame"] == 1
    assert facts["after_keys"] == 17                          # one frame per change, no more
    assert facts["settings"] == [24, "quadratic", "lit_no_ao", "paper", "largest", 32]   # M: cosine -> paper
    assert "radius" in facts["bad_setting"][0] and facts["bad_setting"][1]
    assert facts["resized"] == [400, 260]
    assert all(os.path.getsize(p) > 0 for p in facts["screenshots"])
    assert facts["bad_open"] is False and "bad.obj" in facts["message"]
    assert facts["good_open_scene"].endswith("box.obj")
    assert facts["idle_frames"] == 0                          # on demand: nothing drawn while idle
    assert facts["idle_cpu_s"] < 0.2                          # and next to no CPU (measured ~0.01 s)
