"""The ``lsao`` command: ``lsao render`` (AO of a built-in scene to PNG/EXR) and
``lsao bench`` (timing tables). Bad input exits with status 2 and a one-line message."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

BUILTIN_SCENES = ("demo", "crease")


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
    g.add_argument("--radius", type=float, default=0.5, help="falloff radius in view-space units (default 0.5)")
    g.add_argument("--falloff", choices=("inverse_square", "quadratic"), default="inverse_square")
    g.add_argument("--line-spacing", type=float, default=1.0, help="pixels between lines (default 1)")
    g.add_argument("--sample-spacing", type=int, default=1, help="pixels between samples (default 1)")
    g.add_argument("--stack-capacity", type=int, default=16, help="occluders kept per line (default 16)")
    g.add_argument("--no-normals", action="store_true", help="depth only (the paper's fixed tangent)")


def _settings(args) -> dict:
    return dict(directions=args.directions, radius=args.radius, falloff=args.falloff,
                line_spacing=args.line_spacing, sample_spacing=args.sample_spacing,
                stack_capacity=args.stack_capacity)


def render(args) -> int:
    from . import analytic, ambient_obscurance
    from .image_io import save_image

    scene = analytic.demo_scene() if args.scene == "demo" else analytic.crease_scene()
    frame = scene.render(analytic.default_camera(args.size), args.size)
    normals = None if args.no_normals else frame.normals
    ao = ambient_obscurance(frame.depth, frame.projection, normals=normals, **_settings(args))
    images = {
        "ao": ao,
        "depth": np.where(np.isnan(frame.view_z), 0.0, -frame.view_z / np.nanmax(-frame.view_z)),
        "normals": frame.normals * 0.5 + 0.5,
    }
    for path in args.out:
        path.parent.mkdir(parents=True, exist_ok=True)
        channels = {"image": images[args.mode], "AO": ao}
        if args.extra_channels:
            channels.update({"Z": np.nan_to_num(frame.view_z, nan=np.inf), "N.X": frame.normals[..., 0],
                             "N.Y": frame.normals[..., 1], "N.Z": frame.normals[..., 2]})
        save_image(path, channels, bits=args.bits)
        print(f"wrote {path} ({args.size[0]}x{args.size[1]}, mode {args.mode}, mean AO {ao.mean():.4f})")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="lsao", description="Line-Sweep Ambient Obscurance for moderngl")
    sub = parser.add_subparsers(dest="command", required=True)

    r = sub.add_parser("render", help="render AO of a built-in scene to PNG and/or EXR")
    r.add_argument("--scene", choices=BUILTIN_SCENES, default="demo", help="built-in analytic scene (default demo)")
    r.add_argument("--out", type=_out_path, action="append", required=True,
                   help="output file, .png or .exr (repeat for several)")
    r.add_argument("--size", type=_size, default=(960, 540), help="WxH (default 960x540)")
    r.add_argument("--mode", choices=("ao", "depth", "normals"), default="ao", help="what PNG shows (default ao)")
    r.add_argument("--bits", type=int, choices=(8, 16), default=8, help="PNG bit depth (default 8)")
    r.add_argument("--extra-channels", action="store_true", help="EXR: add view z and normals channels")
    _add_pass_options(r)

    b = sub.add_parser("bench", help="time the pass per stage; writes a markdown report")
    b.add_argument("--out", type=Path, default=None, help="write the report (markdown) here")
    b.add_argument("--repeats", type=int, default=5, help="runs per measurement (default 5)")
    b.add_argument("--quick", action="store_true", help="small sizes only (a smoke run)")

    args = parser.parse_args(argv)
    try:
        if args.command == "render":
            return render(args)
        from .bench import run_benchmarks
        return run_benchmarks(out=args.out, repeats=args.repeats, quick=args.quick)
    except (ValueError, TypeError, OSError, RuntimeError) as exc:
        print(f"lsao: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
