"""``lsao bench``: timing tables, the accuracy, temporal-stability, spokes, lighting and GPU reports."""
from __future__ import annotations

import contextlib
import io
from pathlib import Path

# The reports that always write a file, and where without --out: under out/ of the current
# folder, never the tracked docs/ (`lsao bench accuracy` used to overwrite docs/accuracy.md).
# `make bench` names docs/ itself.
DEFAULT_OUT = {"accuracy": Path("out/accuracy.md"), "lighting": Path("out/lighting.md"), "gpu": Path("out/gpu.md")}


def run(args) -> int:
    """Run a report. With --out (always for accuracy) the report goes to the file and the
    terminal gets a short summary: the file, its title and its sections."""
    if args.what != "accuracy" and args.out is None:
        return _run(args)
    with contextlib.redirect_stdout(io.StringIO()):
        code = _run(args)
    out = args.out or DEFAULT_OUT["accuracy"]
    lines = out.read_text().splitlines() if out.exists() else []
    title = next((line.lstrip("# ") for line in lines if line.startswith("# ")), "report")
    sections = [line[3:] for line in lines if line.startswith("## ")]
    print(f"wrote {out}: {title}, {len(lines)} lines, {len(sections)} sections")
    for name in sections:
        print(f"  {name}")
    return code


def _run(args) -> int:
    if args.what == "stability":
        from .stability import run_stability
        return run_stability(out=args.out)
    if args.what == "spokes":
        from .spokes_report import IMAGE_NAME, run_spokes
        image = None if args.out is None else Path(args.out).parent / "images" / IMAGE_NAME
        return run_spokes(out=args.out, image=image, repeats=args.repeats, quick=args.quick)
    if args.what == "lighting":
        from .lighting import run_lighting
        return run_lighting(out=args.out or DEFAULT_OUT["lighting"], repeats=args.repeats, quick=args.quick)
    if args.what == "gpu":
        from .gpu import SIZES, run_gpu
        text = run_gpu(out=args.out or DEFAULT_OUT["gpu"], sizes=args.sizes or SIZES, frames=args.frames)
        print(text)
        return 0
    if args.what == "accuracy":
        from .accuracy import run_accuracy
        return run_accuracy(out=args.out or DEFAULT_OUT["accuracy"], repeats=args.repeats, quick=args.quick,
                            save=args.save_data, load=args.load_data)
    from .benchmark import run_benchmarks
    return run_benchmarks(out=args.out, repeats=args.repeats, quick=args.quick)


def _sizes(text: str) -> tuple:
    import argparse
    try:
        sizes = tuple(tuple(int(v) for v in part.lower().split("x")) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"sizes must look like 1920x1080,3840x2160, got {text!r}") from None
    if not sizes or any(len(s) != 2 or min(s) < 1 or max(s) > 8192 for s in sizes):
        raise argparse.ArgumentTypeError(f"sizes must be WxH between 1x1 and 8192x8192, got {text!r}")
    return sizes


def add_parser(sub, help: str) -> None:
    """The ``bench`` subcommand of ``lsao`` (``help``: its line in ``lsao --help``)."""
    b = sub.add_parser("bench", help=help)
    b.add_argument("what", nargs="?", choices=("timing", "accuracy", "stability", "spokes", "lighting", "gpu"), default="timing",
                   help="timing (default): stages, resolutions, radius, sky; gpu: every compared method's frame "
                        "time at 1920x1080 and 3840x2160 (timer queries read a frame later; writes out/gpu.md); "
                        "lighting: the pass's lighting options; accuracy: LSAO vs XeGTAO, HBAO+ and the baselines "
                        "against references, with plots; stability: frame-to-frame change of a moving camera; "
                        "spokes: spoke amplitude, specks and stage times of one direction set against the "
                        "interleaved sets, per preset (with --out, also draws images/spokes_top_down.png beside it)")
    b.add_argument("--out", type=Path, default=None,
                   help="write the report (markdown) here and print only a summary (default: print the report; "
                        "accuracy, lighting and gpu write out/accuracy.md, out/lighting.md, out/gpu.md in the current "
                        "folder; make bench gives --out docs/...)")
    b.add_argument("--repeats", type=int, default=5, help="runs per measurement (default 5)")
    b.add_argument("--quick", action="store_true", help="small sizes only (a smoke run)")
    b.add_argument("--save-data", type=Path, default=None, help="bench accuracy: keep the measurements here (pickle)")
    b.add_argument("--load-data", type=Path, default=None,
                   help="bench accuracy: format the report from measurements saved earlier (no measuring)")
    b.add_argument("--sizes", type=_sizes, default=None, help="bench gpu: resolutions, e.g. 1920x1080,3840x2160")
    b.add_argument("--frames", type=int, default=30, help="bench gpu: timed frames per method (default 30)")

    b.set_defaults(run=run, parser=b)
