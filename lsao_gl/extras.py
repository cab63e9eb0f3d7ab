"""The optional parts of lsao_gl and the extra that installs each: an import of a part whose
extra is missing fails with one line that names the extra and the command that installs it."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

# extra -> the modules it brings (import names)
EXTRAS = {
    "app": ("PIL", "OpenEXR", "png", "trimesh", "tqdm"),
    "viewer": ("PIL", "OpenEXR", "png", "trimesh", "tqdm", "glfw"),
    "bench": ("PIL", "OpenEXR", "png", "trimesh", "tqdm", "matplotlib", "embreex"),
}


class MissingExtra(ImportError):
    """A part of lsao_gl was imported without the extra that installs its dependencies."""


def missing_modules(extra: str) -> list:
    """The modules of ``extra`` that cannot be imported (found without importing them)."""
    return [m for m in EXTRAS[extra] if importlib.util.find_spec(m) is None]


def install_hint(extra: str) -> str:
    """A command that installs ``extra``. The package is not on PyPI, so ``pip install
    'lsao_gl[app]'`` fails: an editable install (``make install``) knows its clone and gets its
    path; any other install is told to run pip in the clone. ``sys.executable -m pip`` installs
    into the environment that runs lsao_gl, whichever ``pip`` is first on PATH."""
    root = Path(__file__).resolve().parent.parent
    if (root / "setup.cfg").is_file() and (root / "lsao_gl").is_dir():
        return f"{sys.executable} -m pip install -e '{root}[{extra}]'"
    return f"in the lsao_gl clone: {sys.executable} -m pip install '.[{extra}]'"


def require(extra: str, part: str) -> None:
    """Raise MissingExtra unless every module of ``extra`` can be imported."""
    missing = missing_modules(extra)
    if missing:
        raise MissingExtra(f"{part} needs the [{extra}] extra (missing: {', '.join(missing)}): {install_hint(extra)}")
