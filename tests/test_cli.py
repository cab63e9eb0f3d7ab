import numpy as np
import pytest
from PIL import Image

from lsao_gl import cli
from lsao_gl.image_io import load_exr


def test_render_png_and_exr(tmp_path, ctx):
    png, exr = tmp_path / "ao.png", tmp_path / "ao.exr"
    assert cli.main(["render", "--size", "64x40", "--out", str(png), "--out", str(exr), "--extra-channels"]) == 0
    image = np.asarray(Image.open(png))
    assert image.shape == (40, 64) and image.dtype == np.uint8 and image.min() < 200 and image.max() == 255
    channels = load_exr(exr)
    assert {"AO", "Z", "N.X", "N.Y", "N.Z"} <= set(channels)
    ao = channels["AO"]
    assert ao.shape == (40, 64) and np.isfinite(ao).all() and 0 <= ao.min() < 0.9 and ao.max() <= 1
    # the PNG is the EXR's AO, top row first
    assert np.abs(image[::-1] / 255.0 - ao).max() <= 0.5 / 255 + 1e-6


@pytest.mark.parametrize("mode", ["depth", "normals"])
def test_render_modes(tmp_path, ctx, mode):
    out = tmp_path / f"{mode}.png"
    bits = ["--bits", "16"] if mode == "depth" else []   # 16-bit PNG is single-channel only
    assert cli.main(["render", "--size", "32x24", "--mode", mode, *bits, "--out", str(out)]) == 0
    image = Image.open(out)
    assert image.size == (32, 24) and image.mode == ("I;16" if mode == "depth" else "RGB")


@pytest.mark.parametrize("argv", [
    ["render", "--out", "x.jpg"],
    ["render", "--out", "x.png", "--size", "big"],
    ["render", "--out", "x.png", "--size", "0x10"],
    ["render", "--out", "x.png", "--directions", "abc"],
    ["render"],
    ["fly"],
])
def test_bad_arguments_exit_nonzero(argv, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code != 0


@pytest.mark.parametrize("extra, words", [
    (["--directions", "7"], "even"),
    (["--radius", "-2"], "radius"),
    (["--stack-capacity", "1"], "stack_capacity"),
])
def test_bad_settings_one_line_message(tmp_path, capsys, extra, words):
    assert cli.main(["render", "--size", "8x8", "--out", str(tmp_path / "a.png"), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("lsao: error:") and words in err and "\n" not in err


def test_bench_quick_runs(tmp_path, ctx):
    out = tmp_path / "bench.md"
    assert cli.main(["bench", "--quick", "--repeats", "1", "--out", str(out)]) == 0
    text = out.read_text()
    for heading in ("Stages by resolution", "memory floor", "Radius sweep", "half sky"):
        assert heading in text
