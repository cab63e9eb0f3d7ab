"""The console scripts: ``lsao render`` (lsao_gl.render, extra [app]), ``lsao bench``
(lsao_gl.bench, extra [bench]) and ``lsao-view`` (lsao_gl.viewer, extra [viewer]). Bad input
and a missing extra exit with status 2 and a one-line message."""
from __future__ import annotations

import argparse
import re
import sys

from . import __version__
from .extras import MissingExtra

# An option value that starts with a minus sign but is no option: -30, -.5, -inf, -5x10.
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line, ``PROG: error: MESSAGE (see PROG
    --help)``, with exit status 2, instead of the whole usage text."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def with_negative_values(argv) -> list:
    """``--size -5x10`` -> ``--size=-5x10``: argparse takes a value that starts with a minus sign
    for an option unless it is a plain number; joined, the value reaches its check."""
    argv = list(argv)
    out = []
    i = 0
    while i < len(argv):
        token = argv[i]
        if (token.startswith("--") and "=" not in token and i + 1 < len(argv)
                and _NEGATIVE_VALUE.match(argv[i + 1])):
            out.append(f"{token}={argv[i + 1]}")
            i += 2
        else:
            out.append(token)
            i += 1
    return out


def main(argv=None) -> int:
    parser = OneLineParser(prog="lsao", description="Line-Sweep Ambient Obscurance for moderngl")
    parser.add_argument("--version", action="version", version=f"lsao_gl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    try:
        from .render import cli as render_cli
        render_cli.add_parser(sub)
        from .bench import cli as bench_cli
        bench_cli.add_parser(sub)
    except MissingExtra as exc:
        # the version needs no extra: answer it before saying what the commands need
        version_only = argparse.ArgumentParser(prog="lsao", add_help=False)
        version_only.add_argument("--version", action="version", version=f"lsao_gl {__version__}")
        version_only.parse_known_args(sys.argv[1:] if argv is None else argv)
        print(f"lsao: error: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(with_negative_values(sys.argv[1:] if argv is None else argv))
    prog = f"lsao {args.command}"
    try:
        return args.run(args)
    except MissingExtra as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, OSError, RuntimeError) as exc:   # SceneError is a ValueError
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2


def view(argv=None) -> int:
    """``lsao-view``: the glfw viewer (lsao_gl.viewer, extra [viewer])."""
    try:
        from .viewer.app import main as viewer_main
    except MissingExtra as exc:
        print(f"lsao-view: error: {exc}", file=sys.stderr)
        return 2
    return viewer_main(argv)


if __name__ == "__main__":
    sys.exit(main())
