"""``lsao render``: a scene (or the built-in courtyard) with AO to PNG/EXR, headless.

Every argument is checked before anything is loaded or rendered: a bad one ends the command
with one line ``lsao render: error: ...`` and exit status 2.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..constants import MAX_SIZE
from ..settings import PRESETS, SETTING_CHOICES, Settings
from .renderer import COLOUR_MODES, MODES

GUARD_FRACTION = 0.1   # the default guard band: this fraction of the image's smaller side


def size_argument(text: str) -> tuple:
    """``WxH`` -> (W, H), each 1..MAX_SIZE (an argparse type)."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH such as 640x360, got {text!r}") from None
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise argparse.ArgumentTypeError(f"width and height must be 1..{MAX_SIZE}, got {text!r}")
    return w, h


MODE_HELP = {
    "lit": "lit with AO (the default)", "lit_no_ao": "lit without AO", "ao": "the visibility V",
    "depth": "view depth", "normals": "the G-buffer's view-space normals",
    "split": "left half without AO, right half with", "bent_normals": "the pass's bent normals",
    "multi_bounce": "lit with multi-bounce AO", "specular_occlusion": "the pass's specular occlusion",
}


def _number(low: float = -math.inf, high: float = math.inf, low_open: bool = False, high_open: bool = False,
            unit: str = ""):
    """An argparse type: a finite float within the given range."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        below = value <= low if low_open else value < low
        above = value >= high if high_open else value > high
        if not math.isfinite(value) or below or above:
            if math.isinf(low) and math.isinf(high):
                wanted = "a finite number"
            elif math.isinf(high):
                wanted = f"a finite number {'>' if low_open else '>='} {low:g}{unit}"
            else:
                wanted = f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{unit}"
            raise argparse.ArgumentTypeError(f"must be {wanted}, got {text!r}")
        return value
    return parse


def _out_path(text: str) -> Path:
    path = Path(text)
    if path.suffix.lower() not in (".png", ".exr"):
        raise argparse.ArgumentTypeError(f"output must end in .png or .exr, got {text!r}")
    return path


def folder_problem(folder: Path) -> str | None:
    """Why files cannot be written in ``folder`` (checked before any work), or None. A folder
    that does not exist yet is fine when the nearest existing one is a writable folder (it is
    made when the first file is written)."""
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    try:   # a real probe: os.access says yes to root on a read-only file system
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        return f"cannot write in {existing} ({exc.strerror or exc})"
    return None


def output_problem(path: Path) -> str | None:
    """Why ``path`` cannot be written (checked before any work), or None."""
    if path.is_dir():
        return f"--out {path}: is a folder"
    problem = folder_problem(path.parent)
    if problem:
        return f"--out {path}: {problem}"
    if path.exists() and not os.access(path, os.W_OK):
        return f"--out {path}: the file exists and is not writable"
    return None


# Settings the renderer chooses itself when not given (from the scene and the image size).
_DERIVED_DEFAULTS = {
    "radius": "6%% of the diagonal of the objects the camera frames (flat horizontal parts such as a "
              "ground plane left out)",
    "guard_band": f"{100 * GUARD_FRACTION:.0f}%% of the image's smaller side, less where the image plus the band "
                  f"on each side would exceed {MAX_SIZE} texels (a warning says so)",
}


def add_pass_options(p: argparse.ArgumentParser) -> None:
    """One option per field of lsao_gl.Settings, with its type, default and choices from there,
    plus --preset (lsao_gl.PRESETS). An option given on the command line overrides the preset."""
    g = p.add_argument_group("pass settings (see lsao_gl.Settings; options override --preset)")
    defaults = Settings()
    g.add_argument("--preset", choices=list(PRESETS), default=None,
                   help=f"start from lsao_gl.PRESETS[NAME] (default: the Settings defaults{_same_as_preset(defaults)})")
    for field in dataclasses.fields(Settings):
        flag = "--" + field.name.replace("_", "-")
        if field.name in _DERIVED_DEFAULTS:
            g.add_argument(flag, type=type(field.default), default=None, help=f"default: {_DERIVED_DEFAULTS[field.name]}")
        elif field.name in SETTING_CHOICES:
            g.add_argument(flag, choices=SETTING_CHOICES[field.name], default=None,
                           help=f"default {getattr(defaults, field.name)}")
        elif isinstance(field.default, bool):
            g.add_argument(flag, action=argparse.BooleanOptionalAction, default=None,
                           help=f"default {'on' if field.default else 'off'}")
        else:
            g.add_argument(flag, type=type(field.default), default=None, help=f"default {getattr(defaults, field.name)}")
    g.add_argument("--no-normals", action="store_true",
                   help="ignore the G-buffer's normals: the pass reconstructs them from depth")


def _same_as_preset(settings: Settings) -> str:
    names = [name for name in PRESETS if Settings.preset(name) == settings]
    return f", which are {names[0]!r}" if names else ""


def settings_from(args, **derived) -> Settings:
    """Settings from --preset and the options given (validated: bad values raise ValueError or
    TypeError naming the setting); ``derived`` fills fields the command line left open."""
    given = {f.name: getattr(args, f.name) for f in dataclasses.fields(Settings) if getattr(args, f.name) is not None}
    fields = {**derived, **given}
    return Settings.preset(args.preset, **fields) if args.preset else Settings(**fields)


def guard_band(args) -> tuple:
    """(the guard band in texels per side, the automatic one before it was shrunk or None). The
    pass's depth input is the image plus the band on each side and must fit MAX_SIZE texels per
    side: the automatic band (GUARD_FRACTION of the smaller side) shrinks to fit, so that every
    --size the help allows renders (7000x7000 used to fail after seconds of work)."""
    if args.guard_band is not None:
        return args.guard_band, None
    w, h = args.size
    wanted = round(GUARD_FRACTION * min(w, h))
    fits = (MAX_SIZE - max(w, h)) // 2
    return (wanted, None) if wanted <= fits else (fits, wanted)


def _problem(args) -> str | None:
    """The first contradiction or unusable argument, or None."""
    if args.demo and args.scene is not None:
        return f"--demo renders the built-in courtyard: give either --demo or a scene file ({args.scene}), not both"
    suffixes = {path.suffix.lower() for path in args.out}
    if args.extra_channels and ".exr" not in suffixes:
        return "--extra-channels adds channels to EXR files: give an --out ending in .exr"
    if args.bits is not None and ".png" not in suffixes:
        return "--bits sets the PNG bit depth (EXR is always 32-bit float): give an --out ending in .png"
    seen = {}
    for path in args.out:
        same = seen.setdefault(path.resolve(), path)
        if same is not path:
            return f"--out {path} is given twice" + ("" if str(same) == str(path) else f" (as {same})")
        problem = output_problem(path)
        if problem:
            return problem
    try:
        settings_from(args, radius=1.0, guard_band=0)
    except (ValueError, TypeError) as exc:
        return str(exc)
    w, h = args.size
    if args.guard_band is not None and max(w, h) + 2 * args.guard_band > MAX_SIZE:
        g, fits = args.guard_band, (MAX_SIZE - max(w, h)) // 2
        return (f"--guard-band {g} with --size {w}x{h} makes the depth input {w + 2 * g}x{h + 2 * g}, beyond "
                f"{MAX_SIZE} texels per side: give a --guard-band of at most {fits}, or a smaller --size")
    return None


def _load(args, progress):
    from . import courtyard, load_scene

    if args.scene is None:
        progress("building the courtyard")
        scene = courtyard()
    else:
        scene = load_scene(args.scene, progress=progress)
        for line in scene.warnings:
            print(f"lsao render: warning: {line}", file=sys.stderr)
    return scene.with_ground() if args.ground else scene


def _camera(args, scene):
    from . import Camera

    camera = Camera.for_scene(scene, args.size[0] / args.size[1], yaw=args.yaw, pitch=args.pitch, fov_y=args.fov,
                              orthographic=args.ortho)
    camera.zoom(args.zoom)
    return camera


def render(args) -> int:
    problem = _problem(args)
    if problem:
        args.parser.error(problem)
    guard, wanted = guard_band(args)
    if wanted is not None:
        w, h = args.size
        texels = "texel" if guard == 1 else "texels"
        print(f"lsao render: warning: --size {w}x{h}: the automatic guard band is {guard} {texels} per side, not "
              f"{wanted} ({100 * GUARD_FRACTION:.0f}% of the smaller side), so that the depth input fits {MAX_SIZE} "
              "texels per side (--guard-band sets it)", file=sys.stderr)
    from tqdm import tqdm

    # One step per stage, named while it runs; planned: scene, context, upload, G-buffer, AO,
    # composite, read-back, one per file (loading a file adds its parsing and normals steps).
    planned = 7 + len(args.out)
    # disable=None: a bar on a terminal only (none when stderr is a file or a pipe).
    with tqdm(total=planned, desc="lsao render", unit="step", leave=False, disable=True if args.quiet else None,
              bar_format="{desc}: {n}/{total} {bar} {elapsed} {postfix}") as bar:
        running = []

        def progress(text: str) -> None:
            if running:
                bar.update()          # the previous step is done
            bar.total = max(bar.total, bar.n + 1)
            running[:] = [text]
            bar.set_postfix_str(text)

        code = _render(args, progress)
        bar.total = bar.n + 1
        bar.update()
        return code


def _render(args, progress) -> int:
    from ..context import create_context
    from ..projection import Projection
    from .image_io import save_image
    from .renderer import Renderer

    w, h = args.size
    scene = _load(args, progress)
    progress("creating the GL context")
    ctx = create_context()
    progress(f"uploading {scene.triangle_count} triangles")
    guard = guard_band(args)[0]
    radius = scene.default_radius if args.radius is None else args.radius
    settings = settings_from(args, radius=radius, guard_band=guard)
    renderer = Renderer(ctx, scene, args.size, settings=settings, use_normals=not args.no_normals)
    try:
        camera = _camera(args, scene)
        renderer.render(camera, args.mode, progress=progress)
        progress("reading back")
        image = renderer.read()
        channels = {"image": image, "R": image[..., 0], "G": image[..., 1], "B": image[..., 2]}
        if renderer.last_stages.ao:
            channels["AO"] = renderer.ao.read()
        if args.extra_channels:
            g = guard
            depth = np.frombuffer(renderer.gbuffer.depth.read(), np.float32).reshape(h + 2 * g, w + 2 * g)[g:g + h, g:g + w]
            projection = renderer.gbuffer.projection(camera.projection(w / h))
            channels["Z"] = exr_depth(Projection(projection).view_z(depth))
            if renderer.last_stages.normals:
                n = np.frombuffer(renderer.gbuffer.normals.read(), np.float16).reshape(h + 2 * g, w + 2 * g, 4)
                n = n[g:g + h, g:g + w].astype(np.float32)
                channels.update({"N.X": n[..., 0], "N.Y": n[..., 1], "N.Z": n[..., 2]})
        for path in args.out:
            progress(f"writing {path}")
            path.parent.mkdir(parents=True, exist_ok=True)
            save_image(path, channels, bits=args.bits or 8, srgb=args.mode in COLOUR_MODES)
    finally:
        renderer.release()
    for path in args.out:
        print(f"wrote {path} ({w}x{h}, {scene.name}, mode {args.mode})")
    return 0


def exr_depth(view_z: np.ndarray) -> np.ndarray:
    """The EXR ``Z`` channel: the distance in front of the camera along its view axis (-z in
    view space, so geometry is positive, in scene units), +inf where nothing was hit (sky), as
    OpenEXR's Z convention and most compositors read it."""
    with np.errstate(invalid="ignore"):
        z = -np.asarray(view_z, np.float64)
    return np.where(np.isfinite(z) & (z > 0), z, np.inf).astype(np.float32)


def add_parser(sub, help: str) -> None:
    """The ``render`` subcommand of ``lsao`` (``help``: its line in ``lsao --help``)."""
    r = sub.add_parser(
        "render", help=help,
        description=f"Render SCENE (or the built-in courtyard demo) headless. Colour modes ({', '.join(COLOUR_MODES)}) "
                    "are rendered in linear float: EXR files hold linear radiance as float R, G, B plus the float "
                    "AO; PNG files hold the image sRGB-encoded. The data views "
                    f"({', '.join(m for m in MODES if m not in COLOUR_MODES)}) hold their values as they are in "
                    "both. Progress is shown on a terminal only.")
    r.add_argument("scene", nargs="?", help="scene file; omit it for the built-in courtyard")
    r.add_argument("--demo", action="store_true", help="render the built-in courtyard demo (the default without SCENE)")
    r.add_argument("--out", type=_out_path, action="append", required=True,
                   help="output file, .png or .exr (repeat for several); its folder is made if missing")
    r.add_argument("--size", type=size_argument, default=(960, 540), help=f"WxH, 1..{MAX_SIZE} each (default 960x540)")
    r.add_argument("--mode", choices=MODES, default="lit",
                   help="; ".join(f"{m}: {MODE_HELP[m]}" if m in MODE_HELP else m for m in MODES))
    r.add_argument("--bits", type=int, choices=(8, 16), default=None, help="PNG bit depth (default 8)")
    r.add_argument("--extra-channels", action="store_true",
                   help="EXR: add Z (distance along the view axis, positive, +inf for sky) and the view-space "
                        "normals N.X, N.Y, N.Z")
    r.add_argument("--quiet", action="store_true", help="no progress bar, even on a terminal")
    r.add_argument("--ground", action="store_true",
                   help="put a ground under the scene's lowest point, a square 3 times the objects' larger horizontal "
                        "extent (a floating model gets contact shadows); framing and default radius stay the same")
    c = r.add_argument_group("camera (framed on the scene's objects, a ground plane left out)")
    c.add_argument("--yaw", type=_number(), default=30.0, help="degrees about +y (default 30)")
    c.add_argument("--pitch", type=_number(-89.0, 89.0, unit=" degrees"), default=25.0,
                   help="degrees above the horizon, -89..89 (default 25)")
    c.add_argument("--zoom", type=_number(0.0, low_open=True), default=1.0,
                   help="distance as a fraction of the distance that fits the scene's objects into the image, > 0 "
                        "(default 1; the distance stays "
                        "within 0.001..100 scene radii)")
    c.add_argument("--fov", type=_number(0.0, 180.0, low_open=True, high_open=True, unit=" degrees"), default=50.0,
                   help="vertical field of view in degrees, 0 < fov < 180 (default 50; with --ortho it sets the "
                        "view height at the target)")
    c.add_argument("--ortho", action="store_true", help="orthographic projection")
    add_pass_options(r)
    r.set_defaults(run=render, parser=r)
