"""The console scripts: ``lsao render`` (lsao_gl.render, extra [app]), ``lsao bench``
(lsao_gl.bench, extra [bench]) and ``lsao-view`` (lsao_gl.viewer, extra [viewer]). Bad input
and a missing extra exit with status 2 and a one-line message.

Each command's module is imported only when that command runs: importing them all made every
command need every extra (``lsao render`` asked for [bench]). ``lsao --help`` lists every command
from COMMANDS without importing any of them, with the extra each needs."""
from __future__ import annotations

import argparse
import importlib
import re
import sys

from . import __version__
from .extras import MissingExtra, install_hint, missing_modules

# An option value that starts with a minus sign but is no option: -30, -.5, -inf, -5x10.
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)

# command -> (its module, with add_parser(subparsers, help); the extra it needs; its one-line help)
COMMANDS = {
    "render": ("lsao_gl.render.cli", "app", "render a scene (OBJ, glTF/GLB, PLY, STL) with AO to PNG and/or EXR"),
    "bench": ("lsao_gl.bench.cli", "bench", "benchmarks: per-stage timings, or (bench accuracy) error against time"),
}
VIEWER_EXTRA = "viewer"   # lsao-view, a script of its own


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


def _extra_note(extra: str) -> str:
    """``(extra [app])``, or what to install when it is missing (escaped for argparse's %)."""
    missing = missing_modules(extra)
    note = f"(extra [{extra}])" if not missing else f"(needs the [{extra}] extra, not installed: {install_hint(extra)})"
    return note.replace("%", "%%")


def _command_of(argv) -> str | None:
    """The command named on the command line: its first word that is no option (``lsao``'s own
    options, --help and --version, take no value)."""
    return next((token for token in argv if not token.startswith("-")), None)


def _parser(wanted: str | None) -> OneLineParser:
    """``lsao``'s parser: the full parser of the ``wanted`` command (its module imported), a
    stub that only names every other command and its extra."""
    viewer = ("lsao-view [SCENE]: the interactive viewer, a command of its own "
              + _extra_note(VIEWER_EXTRA).replace("%%", "%"))
    parser = OneLineParser(prog="lsao", description="Line-Sweep Ambient Obscurance for moderngl",
                           epilog=viewer)
    parser.add_argument("--version", action="version", version=f"lsao_gl {__version__}")
    sub = parser.add_subparsers(title="commands", dest="command", required=True,
                                metavar="{" + ",".join(COMMANDS) + "}")
    for name, (module, extra, text) in COMMANDS.items():
        if name == wanted:
            importlib.import_module(module).add_parser(sub, f"{text} {_extra_note(extra)}")
        else:
            sub.add_parser(name, help=f"{text} {_extra_note(extra)}")
    return parser


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    wanted = _command_of(argv)
    if wanted in COMMANDS:
        extra = COMMANDS[wanted][1]
        missing = missing_modules(extra)
        if missing:
            # the version needs no extra: answer it before saying what the command needs
            version_only = argparse.ArgumentParser(prog="lsao", add_help=False)
            version_only.add_argument("--version", action="version", version=f"lsao_gl {__version__}")
            version_only.parse_known_args(argv)
            print(f"lsao {wanted}: error: lsao {wanted} needs the [{extra}] extra (missing: {', '.join(missing)}): "
                  f"{install_hint(extra)}", file=sys.stderr)
            return 2
    try:
        parser = _parser(wanted)
    except MissingExtra as exc:      # a module of the extra found but not importable
        print(f"lsao {wanted}: error: {exc}", file=sys.stderr)
        return 2
    argv = with_negative_values(argv)
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        # argparse blames the top-level parser ("lsao: error: unrecognized arguments") for an
        # option of the command: name the command, whose --help lists its options
        before_command = set(argv[:argv.index(wanted)]) if wanted in argv else set()
        blamed = parser if before_command & set(unknown) else args.parser
        blamed.error(f"unrecognized arguments: {' '.join(unknown)}")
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
