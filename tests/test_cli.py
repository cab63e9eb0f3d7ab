"""``lsao render`` and ``lsao bench``: files decoded and checked, and every bad argument ends
with one line and status 2 before any work."""
import os
import subprocess
import sys
import warnings
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from lsao_gl import cli
from lsao_gl.render.image_io import load_exr, load_png, srgb_decode, srgb_encode

SMALL = ["--size", "64x40", "--quiet"]


def test_render_demo_png_and_exr(tmp_path, ctx):
    png, exr = tmp_path / "lit.png", tmp_path / "lit.exr"
    # full resolution: at 64x40 the presets' half (32x20) leaves the courtyard's AO faint
    assert cli.main(["render", "--demo", *SMALL, "--preset", "high", "--resolution", "1", "--out", str(png),
                     "--out", str(exr), "--extra-channels"]) == 0
    image = np.asarray(Image.open(png))
    assert image.shape == (40, 64, 3) and image.dtype == np.uint8 and image.std() > 5
    channels = load_exr(exr)
    assert {"R", "G", "B", "AO", "Z", "N.X", "N.Y", "N.Z"} <= set(channels)
    ao = channels["AO"]
    assert ao.shape == (40, 64) and np.isfinite(ao).all() and 0 <= ao.min() < 0.9 and ao.max() <= 1
    z = channels["Z"]
    assert (z[np.isfinite(z)] > 0).all() and (z[~np.isfinite(z)] == np.inf).all()   # distance; sky +inf
    n = np.stack([channels[f"N.{c}"] for c in "XYZ"], -1)[np.isfinite(z)]
    assert np.allclose(np.linalg.norm(n, axis=-1), 1.0, atol=2e-3)
    # The PNG is the EXR's linear colour sRGB-encoded and quantised once (top row first) ...
    linear = np.stack([channels[c] for c in "RGB"], -1)
    codes = image[::-1].astype(np.int64)
    assert np.abs(np.round(srgb_encode(linear) * 255) - codes).max() <= 1
    assert np.abs(srgb_decode(codes / 255.0) - linear).max() < 0.0045     # half a code step, decoded
    # ... and the EXR is not the PNG's codes as floats.
    assert np.abs(codes / 255.0 - linear).max() > 0.1


def test_exr_z_is_the_distance_along_the_view_axis(tmp_path, ctx):
    # One convention (OpenEXR's): Z is the positive distance in front of the camera along its
    # axis, in scene units, +inf for sky. It used to hold the negative view z.
    from lsao_gl.render import Camera, load_scene
    quad = tmp_path / "quad.obj"
    quad.write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n")
    exr = tmp_path / "quad.exr"
    assert cli.main(["render", str(quad), *SMALL, "--yaw", "0", "--pitch", "0", "--zoom", "2", "--out", str(exr),
                     "--extra-channels"]) == 0
    z = load_exr(exr)["Z"]
    camera = Camera.for_scene(load_scene(quad), 64 / 40, yaw=0.0, pitch=0.0)
    camera.zoom(2.0)
    expected = -(camera.view() @ np.array([0.0, 0.0, 0.0, 1.0]))[2]     # the plane faces the camera
    hit = np.isfinite(z)
    assert 100 < hit.sum() < z.size and (z[~hit] == np.inf).all()
    assert np.abs(z[hit] / expected - 1).max() < 1e-4


def test_exr_colour_is_linear_in_visibility(tmp_path, ctx):
    # lit = albedo * (ambient * V + sun * n.l): on one flat material, linear radiance is an affine
    # function of the AO channel's V. Display-encoded values are not.
    lit, flat = tmp_path / "lit.exr", tmp_path / "flat.exr"
    argv = ["render", "--demo", "--size", "96x60", "--quiet", "--pitch", "40", "--preset", "high", "--resolution", "1"]
    assert cli.main([*argv, "--out", str(lit), "--out", str(tmp_path / "lit.png"), "--extra-channels"]) == 0
    assert cli.main([*argv, "--mode", "lit_no_ao", "--out", str(flat)]) == 0
    with_ao, without = load_exr(lit), load_exr(flat)
    surface = np.isfinite(with_ao["Z"])                                 # not sky
    values, counts = np.unique(np.round(without["R"][surface], 5), return_counts=True)
    floor = surface & (np.abs(without["R"] - values[counts.argmax()]) < 1e-5)   # the largest evenly lit surface
    v = with_ao["AO"][floor]
    assert floor.sum() > 500 and v.min() < 0.85                         # enough pixels, a real range of V

    def worst_residual(y):
        fit = np.polyfit(v, y, 1)
        return np.abs(np.polyval(fit, v) - y).max()

    exr_residual = worst_residual(with_ao["R"][floor].astype(np.float64))
    png_residual = worst_residual(load_png(tmp_path / "lit.png")[..., 0][floor])
    assert exr_residual < 1e-3 < png_residual


@pytest.mark.parametrize("mode", ["lit", "lit_no_ao", "ao", "depth", "normals", "split"])
def test_every_mode_writes_a_sane_file(tmp_path, ctx, mode):
    out = tmp_path / f"{mode}.png"
    assert cli.main(["render", *SMALL, "--mode", mode, "--out", str(out)]) == 0
    image = np.asarray(Image.open(out)).astype(float)
    assert image.shape == (40, 64, 3) and image.std() > 1.0   # not blank


@pytest.mark.parametrize("mode", ["lit", "ao"])
def test_sixteen_bit_png_is_quantised_from_float(tmp_path, ctx, mode):
    out16, out8, exr = tmp_path / "16.png", tmp_path / "8.png", tmp_path / "f.exr"
    assert cli.main(["render", *SMALL, "--mode", mode, "--bits", "16", "--out", str(out16), "--out", str(exr)]) == 0
    assert cli.main(["render", *SMALL, "--mode", mode, "--out", str(out8)]) == 0
    import png
    width, height, rows, info = png.Reader(filename=str(out16)).read()
    assert (width, height, info["bitdepth"]) == (64, 40, 16)
    codes = np.round(load_png(out16) * 65535).astype(np.int64)
    between = codes[(codes > 0) & (codes < 65535)]          # 0 and 1 are multiples of 257 at any depth
    assert between.size > 100 and np.mean(between % 257 != 0) > 0.9   # not the 8-bit image times 257
    assert np.abs(codes / 257.0 - load_png(out8) * 255).max() <= 0.5 + 1e-6   # the same image, finer
    expected = load_exr(exr)["R"] if mode == "ao" else srgb_encode(load_exr(exr)["R"])
    assert np.abs(codes[..., 0] - expected * 65535).max() <= 0.5 + 1e-3


def test_render_shared_scene(tmp_path, ctx):
    import os
    path = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "scenes", "bunny.obj")
    if not os.path.exists(path):
        pytest.skip("../shared/scenes is absent")
    out = tmp_path / "bunny.png"
    assert cli.main(["render", path, *SMALL, "--mode", "ao", "--out", str(out)]) == 0


def _one_line_error(argv, capsys) -> str:
    """Run ``lsao`` with argv; it must fail with status 2 and one line on stderr, nothing on stdout."""
    try:
        code = cli.main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1, (code, out, err)
    return err.strip()


@pytest.mark.parametrize("extra, words", [
    (["--out", "x.jpg"], "argument --out: output must end in .png or .exr"),
    (["--size", "big"], "argument --size: expected WxH"),
    (["--size", "0x10"], "argument --size: width and height must be 1..8192"),
    (["--size", "-5x10"], "argument --size: width and height must be 1..8192, got '-5x10'"),
    (["--directions", "abc"], "argument --directions: invalid int value"),
    (["--mode", "fancy"], "argument --mode: invalid choice"),
    (["--fov", "0"], "argument --fov: must be in (0, 180) degrees"),
    (["--fov", "-30"], "argument --fov: must be in (0, 180) degrees, got '-30'"),
    (["--fov", "180"], "argument --fov: must be in (0, 180)"),
    (["--fov", "nan"], "argument --fov"),
    (["--zoom", "0"], "argument --zoom: must be a finite number > 0"),
    (["--zoom", "-1"], "argument --zoom: must be a finite number > 0, got '-1'"),
    (["--zoom", "inf"], "argument --zoom"),
    (["--zoom", "nan"], "argument --zoom"),
    (["--yaw", "nan"], "argument --yaw: must be a finite number"),
    (["--pitch", "nan"], "argument --pitch"),
    (["--pitch", "90"], "argument --pitch: must be in [-89, 89] degrees"),
    (["--directions", "7"], "even"),
    (["--radius", "-2"], "radius"),
    (["--radius", "nan"], "radius must be in (0.0, inf), got nan"),
    (["--radius", "inf"], "radius must be in (0.0, inf), got inf"),
    (["--stack-capacity", "1"], "stack_capacity"),
    (["--preset", "quick"], "argument --preset: invalid choice"),
    (["--preset", "ultra", "--directions", "9"], "directions must be even"),
    (["--demo", "scene.obj"], "give either --demo or a scene file (scene.obj)"),
    (["--extra-channels"], "--extra-channels adds channels to EXR files"),
    (["--bits", "16", "--out", "only.exr"], "--bits sets the PNG bit depth"),
])
def test_bad_arguments_one_line_before_any_work(tmp_path, capsys, monkeypatch, extra, words):
    # Nothing may be loaded or rendered: the scene loader is booby-trapped.
    from lsao_gl.render import cli as render_cli
    monkeypatch.setattr(render_cli, "_load", lambda *a: pytest.fail("loaded a scene"))
    monkeypatch.chdir(tmp_path)
    out = [] if "--out" in extra else ["--out", "a.png"]
    err = _one_line_error(["render", "--size", "8x8", *out, *extra], capsys)
    assert err.startswith("lsao render: error: ") and words in err and "lsao render --help" in err
    assert list(tmp_path.iterdir()) == []                      # nothing written


def test_usage_errors_of_the_command_itself(capsys):
    for argv, words in ((["render"], "required: --out"), (["fly"], "invalid choice: 'fly'"), ([], "required")):
        err = _one_line_error(argv, capsys)
        assert words in err and err.startswith(("lsao render: error: ", "lsao: error: "))


def test_version(capsys):
    import lsao_gl
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"lsao_gl {lsao_gl.__version__}"


def test_output_paths_are_checked_before_rendering(tmp_path, capsys, monkeypatch):
    from lsao_gl.render import cli as render_cli
    monkeypatch.setattr(render_cli, "_load", lambda *a: pytest.fail("loaded a scene"))
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    (tmp_path / "folder.png").mkdir()
    for target, words in ((a_file / "x.png", "file.txt is a file, not a folder"),
                          (a_file / "deeper" / "x.png", "file.txt is a file, not a folder"),
                          (tmp_path / "folder.png", "is a folder")):
        err = _one_line_error(["render", "--size", "8x8", "--out", str(tmp_path / "fine.png"), "--out", str(target)],
                              capsys)
        assert words in err and str(target) in err
    assert not (tmp_path / "fine.png").exists()
    if os.geteuid() != 0:      # root may write anywhere: the probe's refusal needs a plain user
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        assert "cannot write in" in _one_line_error(["render", "--out", str(locked / "x.png")], capsys)


def test_help_describes_every_mode(capsys):
    from lsao_gl.render.renderer import MODES
    with pytest.raises(SystemExit):
        cli.main(["render", "--help"])
    text = " ".join(capsys.readouterr().out.split())      # argparse wraps lines
    described = text.rsplit("--mode {", 1)[1].split("--bits", 1)[0]     # the option, not the usage line
    assert all(f"{mode}: " in described for mode in MODES), described


def test_the_same_output_twice_is_an_error(tmp_path, capsys, monkeypatch):
    # used to write the file twice without a word
    from lsao_gl.render import cli as render_cli
    monkeypatch.setattr(render_cli, "_load", lambda *a: pytest.fail("loaded a scene"))
    monkeypatch.chdir(tmp_path)
    for first, second, words in (("a.png", "a.png", "--out a.png is given twice"),
                                 ("a.png", "./sub/../a.png", "--out sub/../a.png is given twice (as a.png)")):
        err = _one_line_error(["render", "--size", "8x8", "--out", first, "--out", "b.exr", "--out", second], capsys)
        assert err.startswith("lsao render: error: " + words), err
    assert not (tmp_path / "a.png").exists()


def test_scene_warnings_one_line_each(tmp_path, ctx):
    # A missing material library and an unreadable texture: the render goes on, and each says
    # so in one line (trimesh only logged them at debug level).
    (tmp_path / "tex.mtl").write_text("newmtl m\nKd 1 0 0\nmap_Kd -bm 1 broken.png\n")
    (tmp_path / "broken.png").write_text("not a png")
    scene = tmp_path / "scene.obj"
    scene.write_text("mtllib gone.mtl\nmtllib tex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                     "f 1 2 3\nf 1 3 4\n")
    run = subprocess.run([sys.executable, "-m", "lsao_gl.cli", "render", str(scene), *SMALL, "--out",
                          str(tmp_path / "x.png")], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and (tmp_path / "x.png").stat().st_size > 0, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 2 and all(line.startswith(f"lsao render: warning: {scene}: ") for line in lines), lines
    assert "material library gone.mtl not found" in lines[0]
    assert "texture broken.png (in tex.mtl) cannot be read" in lines[1]


def test_missing_folders_are_made(tmp_path, ctx):
    out = tmp_path / "a" / "b" / "x.png"
    assert cli.main(["render", *SMALL, "--out", str(out)]) == 0 and out.stat().st_size > 0


def test_preset_and_overrides_reach_the_pass(tmp_path, monkeypatch):
    from lsao_gl import PRESETS, Settings
    from lsao_gl.render import cli as render_cli
    seen = []
    monkeypatch.setattr(render_cli, "_render", lambda args, progress: seen.append(args) or 0)
    assert cli.main(["render", "--quiet", "--out", str(tmp_path / "x.png"), "--preset", "low",
                     "--stack-capacity", "4"]) == 0
    settings = render_cli.settings_from(seen[0], radius=1.0, guard_band=0)
    assert settings == Settings(**{**PRESETS["low"], "stack_capacity": 4, "radius": 1.0})
    assert cli.main(["render", "--quiet", "--out", str(tmp_path / "x.png")]) == 0
    assert render_cli.settings_from(seen[1], radius=1.0, guard_band=0) == Settings(radius=1.0)   # Settings' defaults


@pytest.mark.parametrize("name, content, words", [
    ("missing.obj", None, "no such file"),
    ("scene.fbx", b"x", "unsupported extension"),
    ("noise.obj", bytes(range(256)) * 8, "malformed"),
    ("words.obj", b"hello there\nthis is no mesh\n", "malformed"),
    ("noise.stl", bytes(range(255, -1, -1)) * 8, "malformed"),
    ("inf.obj", b"v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "not finite"),
    ("huge.obj", b"v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "beyond the +-1e+09"),
    # within float32 but not its arithmetic: used to be four numpy warnings, then a message
    # without the file ("projection is not invertible")
    ("far.obj", b"v 1e38 0 0\nv 0 1e38 0\nv 0 0 1e38\nv -1e38 0 0\nf 1 2 3\nf 2 3 4\n", "beyond the +-1e+09"),
    # used to render an empty sky image with status 0
    ("flat.obj", b"v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\nf 1 1 2\n", "all 2 triangles are degenerate"),
    # used to say "FileNotFoundError: model.gltf", a file the user never had
    ("scene.gltf", b"this is not json", "not glTF JSON"),
])
def test_scene_errors_name_the_path_as_given(tmp_path, capsys, monkeypatch, name, content, words):
    (tmp_path / "sub").mkdir()
    if content is not None:
        (tmp_path / "sub" / name).write_bytes(content)
    monkeypatch.chdir(tmp_path)
    given = os.path.join(".", "sub", name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no numpy warning before the message
        err = _one_line_error(["render", given, "--size", "8x8", "--quiet", "--out", "a.png"], capsys)
    assert err.startswith(f"lsao render: error: {given}: ") and words in err and "model.gltf" not in err


def test_progress_only_on_a_terminal(tmp_path):
    argv = [sys.executable, "-m", "lsao_gl.cli", "render", "--size", "32x20"]
    piped = subprocess.run([*argv, "--out", str(tmp_path / "a.png")], capture_output=True, text=True, timeout=120)
    assert piped.returncode == 0 and piped.stderr == ""       # stderr is a pipe: no bar
    assert piped.stdout.strip() == f"wrote {tmp_path / 'a.png'} (32x20, courtyard, mode lit)"
    import fcntl
    import pty
    import struct
    import termios
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 160, 0, 0))   # a terminal has a width
    run = subprocess.Popen([*argv, "--out", str(tmp_path / "b.png")], stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    shown = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:      # the terminal closed with the process
            break
        if not chunk:
            break
        shown += chunk
    os.close(leader)
    assert run.wait(timeout=120) == 0
    text = shown.decode(errors="replace")
    for step in ("building the courtyard", "G-buffer", "AO pass", "composite", "writing"):
        assert step in text, text[-2000:]


def test_bench_quick_runs(tmp_path, ctx, capsys):
    out = tmp_path / "bench.md"
    assert cli.main(["bench", "--quick", "--repeats", "1", "--out", str(out)]) == 0
    text = out.read_text()
    for heading in ("step by step", "The per-pixel stages", "The frontier", "What the sweep does, counted",
                    "Bytes per", "Memory each pass",
                    "model of the frame", "Stages by resolution", "memory floor", "Radius sweep", "half sky"):
        assert heading in text
    # every method of the flow section has its row, and the steps that change nothing keep the error
    for label in ("old flow", "own records", "LSAO low", "the paper's algorithm", "XeGTAO ultra", "HBAO+ defaults"):
        assert label in text
    assert (tmp_path / "images" / "frontier.png").exists()
    # the terminal gets a summary of the file, not the report, and no progress bar off a terminal
    printed, errors = capsys.readouterr()
    assert errors == ""
    assert printed.startswith(f"wrote {out}: ") and "The analytic demo" in printed
    assert "|" not in printed and len(printed.splitlines()) < 12


def test_bench_spokes_quick(tmp_path, ctx, capsys):
    """``lsao bench spokes --quick --out``: the report's tables and the README's crop, and the
    figures say what the sets do: the default's spokes far below one set of the same K."""
    from PIL import Image

    from lsao_gl.bench.spokes_report import CONFIGS, CROP_SCALE, crop_at

    out = tmp_path / "spokes.md"
    assert cli.main(["bench", "spokes", "--quick", "--repeats", "1", "--out", str(out)]) == 0
    text = out.read_text()
    assert printed_summary(capsys, out)
    rows = [line.strip("| ").split(" | ") for line in text.splitlines()
            if line.startswith("| ") and not line.startswith("| settings")]
    spokes = {row[0]: float(row[3]) for row in rows if len(row) == 8}       # the spoke table
    times = {row[0]: float(row[-1]) for row in rows if len(row) == 9}       # the stage table
    assert set(spokes) == set(times) == {label for label, _ in CONFIGS}
    sections = {part.split("\n", 1)[0]: part for part in text.split("\n## ")[1:]}
    for heading in ("Spoke amplitude", "Grazing streaks", "Specks", "Temporal stability", "Mean error", "Time per stage"):
        part = next(body for title, body in sections.items() if title.startswith(heading))
        rows_here = [line for line in part.splitlines() if line.startswith("| ") and not line.startswith("| settings")]
        assert len(rows_here) == len(CONFIGS), heading
    assert spokes["default: K = 8 in 2x2 sets"] < spokes["K = 8, one set"] / 4
    assert spokes["default: K = 8 in 2x2 sets"] <= 0.005
    image = Image.open(tmp_path / "images" / "spokes_top_down.png")
    left, top, right, bottom = crop_at((320, 180))       # --quick judges specks (and draws) at 320x180
    assert image.size[0] == 2 * (right - left) * CROP_SCALE + 8 and image.size[1] == (bottom - top) * CROP_SCALE + 20


def printed_summary(capsys, out) -> bool:
    printed, errors = capsys.readouterr()
    return errors == "" and printed.startswith(f"wrote {out}: ") and "|" not in printed


def test_sizes_near_the_limit_shrink_the_automatic_guard_band(tmp_path, ctx, capsys):
    # --size 8190x24: the automatic guard band (10 % of the smaller side: 2 texels) would make
    # the pass's depth input 8194 texels wide. It used to fail after the scene, the context and
    # the upload ("input size (8194, 28) exceeds 8192 texels per side", naming no option); the
    # band now shrinks to fit and one warning line says so. (7000x7000 is the same case.)
    out = tmp_path / "wide.png"
    assert cli.main(["render", "--size", "8190x24", "--quiet", "--out", str(out)]) == 0
    printed, errors = capsys.readouterr()
    assert errors == ("lsao render: warning: --size 8190x24: the automatic guard band is 1 texel per side, not 2 "
                      "(10% of the smaller side), so that the depth input fits 8192 texels per side (--guard-band "
                      "sets it)\n")
    image = np.asarray(Image.open(out))
    assert image.shape == (24, 8190, 3) and image.std() > 1.0
    from lsao_gl.render import cli as render_cli
    for size, band in (("7000x7000", 596), ("8192x8192", 0), ("960x540", 54)):
        args = SimpleNamespace(size=render_cli.size_argument(size), guard_band=None)
        assert render_cli.guard_band(args)[0] == band


@pytest.mark.parametrize("extra, words", [
    (["--size", "8000x40", "--guard-band", "100"],
     "--guard-band 100 with --size 8000x40 makes the depth input 8200x240, beyond 8192 texels per side: "
     "give a --guard-band of at most 96, or a smaller --size"),
    (["--size", "8192x10", "--guard-band", "1"], "--guard-band 1 with --size 8192x10"),
])
def test_a_guard_band_that_does_not_fit_names_both_options(tmp_path, capsys, monkeypatch, extra, words):
    from lsao_gl.render import cli as render_cli
    monkeypatch.setattr(render_cli, "_load", lambda *a: pytest.fail("loaded a scene"))
    monkeypatch.chdir(tmp_path)
    err = _one_line_error(["render", "--out", "a.png", *extra], capsys)
    assert err.startswith("lsao render: error: " + words) and "'lsao render --help'" in err, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv, prog, unknown", [
    (["render", "--msaa", "4", "--out", "a.png"], "lsao render", "--msaa"),
    (["render", "--demo", "--out", "a.png", "--msaa", "--colour=red"], "lsao render", "--msaa --colour=red"),
    (["bench", "--msaa"], "lsao bench", "--msaa"),
])
def test_unknown_options_name_their_command(tmp_path, capsys, monkeypatch, argv, prog, unknown):
    # used to say "lsao: error: unrecognized arguments" and point to `lsao --help`, which does not
    # list the command's options
    from lsao_gl.render import cli as render_cli
    monkeypatch.setattr(render_cli, "_load", lambda *a: pytest.fail("loaded a scene"))
    monkeypatch.chdir(tmp_path)
    err = _one_line_error(argv, capsys)
    assert err == f"{prog}: error: unrecognized arguments: {unknown} (see '{prog} --help')"


@pytest.mark.parametrize("what, module, function", [("accuracy", "lsao_gl.bench.accuracy", "run_accuracy"),
                                                     ("lighting", "lsao_gl.bench.lighting", "run_lighting"),
                                                     ("gpu", "lsao_gl.bench.gpu", "run_gpu")])
def test_bench_reports_default_to_out_not_the_tracked_docs(tmp_path, monkeypatch, capsys, what, module, function):
    # `lsao bench accuracy` (lighting, gpu) overwrote the tracked docs/accuracy.md of wherever it
    # ran; without --out they now write out/NAME.md there (make bench names docs/ itself).
    import importlib
    from pathlib import Path
    seen = []

    def report(out, **options):        # the report itself is measured elsewhere: only where it goes
        seen.append(Path(out))
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(f"# The {what} report\n\n## A section\n")
        return "text" if what == "gpu" else 0

    monkeypatch.setattr(importlib.import_module(module), function, report)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["bench", what]) == 0
    assert seen == [Path("out") / f"{what}.md"]
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == ["out", f"out/{what}.md"]
    if what == "accuracy":
        assert capsys.readouterr().out.startswith(f"wrote out/{what}.md: The {what} report, 3 lines, 1 sections")


def test_make_bench_names_docs_itself():
    makefile = open(os.path.join(os.path.dirname(__file__), "..", "Makefile")).read()
    recipe = makefile.split("\nbench:", 1)[1]
    assert "lsao bench --out docs/benchmark.md" in recipe and "lsao bench accuracy --out docs/accuracy.md" in recipe
