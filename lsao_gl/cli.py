"""The ``lsao`` command: ``lsao render`` (AO of a built-in scene to PNG/EXR) and
``lsao bench`` (timing tables). Bad input exits with status 2 and a one-line message."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .renderer import MODES


def _size(text: str) -> tuple:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 640x360, got {text!r}") from None
    if w < 1 or h < 1 or max(w, h) > 8192:
        raise argparse.ArgumentTypeError(f"size must be between 1x1 and 8192x8192, got {text!r}")
    return w, h


def _out_path(text: str) -> Path:
    path = Path(text)
    if path.suffix.lower() not in (".png", ".exr"):
        raise argparse.ArgumentTypeError(f"output must end in .png or .exr, got {text!r}")
    return path


def _add_pass_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("pass settings (see lsao_gl.Settings)")
    g.add_argument("--directions", type=int, default=16, help="sweep directions K, even, 2..64 (default 16)")
    g.add_argument("--radius", type=float, default=None,
                   help="falloff radius in scene units (default: 6%% of the scene's bounding-box diagonal)")
    g.add_argument("--falloff", choices=("inverse_square", "quadratic"), default="inverse_square")
    g.add_argument("--line-spacing", type=float, default=1.0, help="pixels between lines (default 1)")
    g.add_argument("--sample-spacing", type=int, default=1, help="pixels between samples (default 1)")
    g.add_argument("--stack-capacity", type=int, default=16,
                   help="polyline vertices (stack) or occluders (largest) kept per line (default 16)")
    g.add_argument("--estimator", choices=("paper", "horizon", "cosine"), default="cosine",
                   help="paper (depth only, fixed tangent), horizon (sin h - sin t) or cosine "
                        "(default: GTAO's slice integral)")
    g.add_argument("--occluders", choices=("largest", "stack"), default="stack",
                   help="largest occluder per line (the paper, O(1)) or walk the line's polyline (default)")
    g.add_argument("--guard-band", type=int, default=None,
                   help="texels per side rendered beyond the image (default: 10%% of the smaller side)")
    g.add_argument("--no-normals", action="store_true",
                   help="ignore the G-buffer's normals: the pass reconstructs them from depth")


def _settings(args) -> dict:
    return dict(directions=args.directions, falloff=args.falloff,
                line_spacing=args.line_spacing, sample_spacing=args.sample_spacing,
                stack_capacity=args.stack_capacity, estimator=args.estimator, occluders=args.occluders)


def _load(args):
    from .scene import courtyard, load_scene

    if args.demo or args.scene is None:
        return courtyard()
    return load_scene(args.scene)


def _camera(args, scene):
    from .scene import Camera

    camera = Camera.framing(scene.bounds, yaw=args.yaw, pitch=args.pitch, fov_y=args.fov, orthographic=args.ortho)
    camera.zoom(args.zoom)
    return camera


def render(args) -> int:
    from tqdm import tqdm

    w, h = args.size
    guard = round(0.1 * min(w, h)) if args.guard_band is None else args.guard_band
    with tqdm(total=4, desc="lsao render", unit="step", leave=False, disable=args.quiet) as steps:
        return _render(args, steps, guard)


def _render(args, steps, guard) -> int:
    from .context import create_context
    from .image_io import save_image
    from .projection import Projection
    from .renderer import Renderer

    w, h = args.size
    steps.set_postfix_str("loading scene")
    scene = _load(args)
    steps.update()
    ctx = create_context()
    steps.set_postfix_str(f"uploading {scene.triangle_count} triangles")
    radius = scene.default_radius if args.radius is None else args.radius
    renderer = Renderer(ctx, scene, args.size, use_normals=not args.no_normals, guard_band=guard, radius=radius,
                        **_settings(args))
    steps.update()
    try:
        camera = _camera(args, scene)
        steps.set_postfix_str(f"rendering {args.mode}")
        renderer.render(camera, args.mode)
        image = renderer.read() / 255.0
        channels = {"image": image, "R": image[..., 0], "G": image[..., 1], "B": image[..., 2]}
        if renderer.last_stages.ao:
            channels["AO"] = renderer.ao.read()
        if args.extra_channels:
            g = guard
            depth = np.frombuffer(renderer.gbuffer.depth.read(), np.float32).reshape(h + 2 * g, w + 2 * g)[g:g + h, g:g + w]
            projection = renderer.gbuffer.projection(camera.projection(w / h))
            channels["Z"] = np.nan_to_num(Projection(projection).view_z(depth), nan=np.inf).astype(np.float32)
            if renderer.last_stages.normals:
                n = np.frombuffer(renderer.gbuffer.normals.read(), np.float16).reshape(h + 2 * g, w + 2 * g, 4)
                n = n[g:g + h, g:g + w].astype(np.float32)
                channels.update({"N.X": n[..., 0], "N.Y": n[..., 1], "N.Z": n[..., 2]})
        steps.update()
        steps.set_postfix_str("writing")
        for path in args.out:
            path.parent.mkdir(parents=True, exist_ok=True)
            save_image(path, channels, bits=args.bits)
        steps.update()
        for path in args.out:
            print(f"wrote {path} ({w}x{h}, {scene.name}, mode {args.mode})")
    finally:
        renderer.release()
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="lsao", description="Line-Sweep Ambient Obscurance for moderngl")
    sub = parser.add_subparsers(dest="command", required=True)

    r = sub.add_parser("render", help="render a scene (OBJ, glTF/GLB, PLY, STL) with AO to PNG and/or EXR",
                       description="Render SCENE (or the built-in courtyard demo) headless. EXR files hold the "
                                   "image as float R, G, B plus the float AO; PNG holds the image.")
    r.add_argument("scene", nargs="?", type=Path, help="scene file; omit (or --demo) for the built-in courtyard")
    r.add_argument("--demo", action="store_true", help="render the built-in courtyard demo")
    r.add_argument("--out", type=_out_path, action="append", required=True,
                   help="output file, .png or .exr (repeat for several)")
    r.add_argument("--size", type=_size, default=(960, 540), help="WxH (default 960x540)")
    r.add_argument("--mode", choices=MODES, default="lit",
                   help="lit (default), lit_no_ao, ao, depth, normals or split (left without AO, right with)")
    r.add_argument("--bits", type=int, choices=(8, 16), default=8, help="PNG bit depth (default 8)")
    r.add_argument("--extra-channels", action="store_true", help="EXR: add view z (Z) and normals (N.X, N.Y, N.Z)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    c = r.add_argument_group("camera (framed from the scene bounds)")
    c.add_argument("--yaw", type=float, default=30.0, help="degrees about +y (default 30)")
    c.add_argument("--pitch", type=float, default=25.0, help="degrees above the horizon (default 25)")
    c.add_argument("--zoom", type=float, default=0.65, help="distance as a fraction of the framing distance")
    c.add_argument("--fov", type=float, default=50.0, help="vertical field of view, degrees (default 50)")
    c.add_argument("--ortho", action="store_true", help="orthographic projection")
    _add_pass_options(r)

    b = sub.add_parser("bench", help="benchmarks: per-stage timings, or (bench accuracy) error against time")
    b.add_argument("what", nargs="?", choices=("timing", "accuracy", "stability"), default="timing",
                   help="timing (default): stages, resolutions, radius, sky; accuracy: LSAO vs HBAO vs GTAO "
                        "against references, with plots; stability: frame-to-frame change of a moving camera")
    b.add_argument("--out", type=Path, default=None, help="write the report (markdown) here")
    b.add_argument("--repeats", type=int, default=5, help="runs per measurement (default 5)")
    b.add_argument("--quick", action="store_true", help="small sizes only (a smoke run)")

    args = parser.parse_args(argv)
    try:
        if args.command == "render":
            return render(args)
        if args.what == "stability":
            from .stability import run_stability
            return run_stability(out=args.out)
        if args.what == "accuracy":
            from .accuracy import run_accuracy
            return run_accuracy(out=args.out or Path("docs/accuracy.md"), repeats=args.repeats, quick=args.quick)
        from .bench import run_benchmarks
        return run_benchmarks(out=args.out, repeats=args.repeats, quick=args.quick)
    except (ValueError, TypeError, OSError, RuntimeError) as exc:   # SceneError is a ValueError
        print(f"lsao: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
