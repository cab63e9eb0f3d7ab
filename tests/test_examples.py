"""The drop-in examples run and their AO only ever darkens."""
import os
import subprocess
import sys

import numpy as np
import pytest

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples")
sys.path.insert(0, EXAMPLES)


def test_minimal_app_gains_ao(tmp_path, ctx):
    import minimal_app
    with_ao = minimal_app.main(str(tmp_path / "ao.png"), use_ao=True, size=(160, 100)).astype(int)
    without = minimal_app.main(str(tmp_path / "no.png"), use_ao=False, size=(160, 100)).astype(int)
    diff = without - with_ao
    assert diff.min() >= -1                  # AO never brightens (up to rounding)
    assert (diff > 8).sum() > 50             # and visibly darkens contacts and creases


def test_moderngl_window_app_runs_headless(tmp_path):
    pytest.importorskip("moderngl_window")
    run = subprocess.run([sys.executable, os.path.join(EXAMPLES, "moderngl_window_app.py"), "--window", "headless",
                          "--backend", "egl", "--frames", "2", "--size", "160x100"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    frame = np.load(tmp_path / "moderngl_window_app_last_frame.npy")
    assert frame.shape == (100, 160, 3) and frame.std() > 5
