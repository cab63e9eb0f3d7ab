"""examples/pyglet_app.py runs headless (pyglet 2 on EGL), writes only what it is told to, and its
AO (radius from lsao_gl.suggest_radius) only ever darkens the app's own frame."""
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "examples", "pyglet_app.py")


def _run(tmp_path, *extra):
    run = subprocess.run([sys.executable, EXAMPLE, "--headless", "--size", "160x100", *extra], cwd=tmp_path,
                         capture_output=True, text=True, timeout=180)
    if run.returncode != 0 and "pyglet" in run.stderr and ("EGL" in run.stderr or "headless" in run.stderr.lower()):
        pytest.skip(f"pyglet has no headless EGL display here: {run.stderr.strip().splitlines()[-1]}")
    assert run.returncode == 0, run.stderr[-3000:]


def test_pyglet_app_runs_headless_and_writes_nothing(tmp_path):
    pytest.importorskip("pyglet")
    _run(tmp_path, "--frames", "3")
    assert list(tmp_path.iterdir()) == []


def test_pyglet_app_gains_ao(tmp_path):
    pytest.importorskip("pyglet")
    _run(tmp_path, "--frames", "1", "--out", "ao.png")
    _run(tmp_path, "--frames", "1", "--out", "plain.png", "--no-ao")
    with_ao, without = (np.asarray(Image.open(tmp_path / name)).astype(int) for name in ("ao.png", "plain.png"))
    diff = without - with_ao
    assert with_ao.shape == (100, 160, 3)
    assert diff.min() >= -1                     # AO never brightens (up to rounding)
    assert (diff > 8).sum() > 50                # and darkens contacts and creases (measured: ~2400 of 16000 pixels)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ao.png", "plain.png"]


def test_pyglet_app_out_needs_frames(tmp_path):
    # --out without --frames ran until the window closed and saved nothing, without a word
    pytest.importorskip("pyglet")
    run = subprocess.run([sys.executable, EXAMPLE, "--headless", "--out", "f.png"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "--out saves the last frame: give --frames N too" in run.stderr
    assert list(tmp_path.iterdir()) == []
