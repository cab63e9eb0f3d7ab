"""The package's shape: the core imports moderngl and numpy only, each optional part names its
extra when missing, and the host/GPU contract (settings roles, uniform blocks, strict uniforms)."""
import dataclasses
import os
import subprocess
import sys

import pytest

import lsao_gl
from lsao_gl import lsao_pass
from lsao_gl.compute_pass import ComputePass
from lsao_gl.extras import EXTRAS
from lsao_gl.uniform_block import FRAME, LINES

OPTIONAL = sorted({m for mods in EXTRAS.values() for m in mods} | {"pyrr", "moderngl_window", "hypothesis", "pyglet"})


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_core_imports_nothing_optional_and_runs_without_it():
    # Block every optional dependency, then use the pass through its numpy API.
    code = (f"import sys\nfor m in {OPTIONAL!r}: sys.modules[m] = None\n"
            "import numpy as np, lsao_gl\n"
            "d = np.full((16, 16), 5.0, np.float32)\n"
            "v = lsao_gl.ambient_obscurance(d, lsao_gl.perspective(60, 1, 0.1, 100), linear_depth=True)\n"
            "print(v.shape, float(v.min()))\n"
            f"print(sorted(m for m in {OPTIONAL!r} if sys.modules.get(m) is not None))")
    result = _python(code)
    assert result.returncode == 0, result.stderr
    shape, loaded = result.stdout.splitlines()
    assert shape.startswith("(16, 16)") and loaded == "[]"


def test_plain_import_loads_no_optional_module():
    result = _python(f"import sys, lsao_gl, lsao_gl.testing\nprint([m for m in {OPTIONAL!r} if m in sys.modules])")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


@pytest.mark.parametrize("module, extra", [("lsao_gl.render", "app"), ("lsao_gl.bench", "bench")])
def test_missing_extra_is_named(module, extra):
    result = _python(f"import sys\nsys.modules['trimesh'] = None\nimport {module}")
    assert result.returncode != 0
    last = result.stderr.strip().splitlines()[-1]
    assert f"needs the [{extra}] extra" in last and "trimesh" in last
    # a command that works from the clone: the package is not on PyPI ('lsao_gl[app]' was the hint)
    assert f"lsao_gl[{extra}]" not in last and f" -m pip install " in last and f"[{extra}]'" in last
    assert last.endswith(f"-m pip install -e '{ROOT}[{extra}]'")      # this editable install's clone


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(lsao_gl.__file__)))
BIN = os.path.dirname(sys.executable)
# the part each extra installs: its modules must all import with that extra alone
PARTS = {"app": "lsao_gl.render", "viewer": "lsao_gl.viewer", "bench": "lsao_gl.bench"}


def _without(tmp_path, extra, *argv, script="lsao"):
    """Run a console script with every optional module outside ``extra`` unimportable, as in an
    environment where only that extra was installed (None: the core alone). A sitecustomize.py
    on PYTHONPATH blocks them before lsao_gl starts; nothing is uninstalled."""
    kept = set(EXTRAS[extra]) if extra else set()
    blocked = sorted(set(OPTIONAL) - kept)
    (tmp_path / "sitecustomize.py").write_text(f"import sys\nfor m in {blocked!r}: sys.modules[m] = None\n")
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    program = os.path.join(BIN, script)
    if not os.path.exists(program):      # not run from the venv: the entry points' functions
        entry = "main" if script == "lsao" else "view"
        command = [sys.executable, "-c", f"import sys; from lsao_gl.cli import {entry}; sys.exit({entry}())"]
    else:
        command = [program]
    return subprocess.run([*command, *argv], capture_output=True, text=True, timeout=180, cwd=tmp_path, env=env)


def _needs(run, command, extra):
    """``run`` failed in one line saying that ``command`` needs ``extra`` and how to install it."""
    assert run.returncode == 2 and run.stdout == "" and run.stderr.count("\n") == 1, (run.stdout, run.stderr)
    assert run.stderr.startswith(f"{command}: error: {command} needs the [{extra}] extra (missing: "), run.stderr
    assert run.stderr.rstrip().endswith(f"-m pip install -e '{ROOT}[{extra}]'"), run.stderr


@pytest.mark.parametrize("extra", ["app", "viewer", "bench", None])
def test_each_extra_alone_runs_what_it_gives(tmp_path, extra):
    # Each extra alone gives what the README says: [app] `lsao render`, [viewer] `lsao-view`,
    # [bench] `lsao bench`. `lsao render` used to need [bench] too (lsao_gl.cli imported every
    # command's module), and so did `lsao render --help`.
    gives = {"app": {"render"}, "viewer": {"render", "view"}, "bench": {"render", "bench"}, None: set()}[extra]
    listing = _without(tmp_path, extra, "--help")
    assert listing.returncode == 0, listing.stderr
    text = " ".join(listing.stdout.split())
    for command, needed in (("render", "app"), ("bench", "bench")):
        line = text.split(f" {command} ", 1)[1]
        assert (f"(extra [{needed}])" in line) == (command in gives), text
        assert (f"(needs the [{needed}] extra, not installed: " in line) == (command not in gives), text
    assert "lsao-view [SCENE]" in text and ("(extra [viewer])" in text) == ("view" in gives), text
    if "render" in gives:
        run = _without(tmp_path, extra, "render", "--demo", "--size", "48x32", "--quiet", "--out", "x.png")
        assert run.returncode == 0 and (tmp_path / "x.png").stat().st_size > 0, run.stderr
    else:
        _needs(_without(tmp_path, extra, "render", "--demo", "--out", "x.png"), "lsao render", "app")
        _needs(_without(tmp_path, extra, "render", "--help"), "lsao render", "app")
    if "bench" in gives:
        run = _without(tmp_path, extra, "bench", "--help")
        assert run.returncode == 0 and "accuracy" in run.stdout, run.stderr
    else:
        _needs(_without(tmp_path, extra, "bench", "--quick"), "lsao bench", "bench")
    if "view" in gives:
        run = _without(tmp_path, extra, "--help", script="lsao-view")
        assert run.returncode == 0 and "--screenshot-dir" in run.stdout, run.stderr
    else:
        _needs(_without(tmp_path, extra, script="lsao-view"), "lsao-view", "viewer")
    version = _without(tmp_path, extra, "--version")
    assert version.returncode == 0 and version.stdout.strip() == f"lsao_gl {lsao_gl.__version__}"
    if extra is not None:
        # every module of the extra's part imports with that extra alone (not only the commands' own)
        code = (f"import importlib, pkgutil, {PARTS[extra]} as part\n"
                "for info in pkgutil.walk_packages(part.__path__, part.__name__ + '.'):\n"
                "    importlib.import_module(info.name)\nprint('ok')")
        (tmp_path / "walk.py").write_text(code)
        run = subprocess.run([sys.executable, str(tmp_path / "walk.py")], capture_output=True, text=True,
                             timeout=180, env=dict(os.environ, PYTHONPATH=str(tmp_path)))
        assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]


def test_cli_without_its_extra_says_so_in_one_line():
    result = _python("import sys\nsys.modules['trimesh'] = None\nfrom lsao_gl.cli import main\n"
                     "sys.exit(main(['render', '--demo', '--out', 'x.png']))")
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "[app]" in result.stderr


def test_version_needs_no_extra():
    # A core-only install: `lsao --version` used to fail asking for the [app] extra.
    code = (f"import sys\nfor m in {OPTIONAL!r}: sys.modules[m] = None\n"
            "from lsao_gl.cli import main\nsys.exit(main(['--version']))")
    result = _python(code)
    assert result.returncode == 0 and result.stdout.strip() == f"lsao_gl {lsao_gl.__version__}", result.stderr


def test_every_setting_has_a_gpu_role():
    fields = {f.name for f in dataclasses.fields(lsao_gl.Settings)}
    assert set(lsao_pass.GPU_ROLES) == fields
    assert all(set(roles) <= {"layout", "variant", "block"} and roles for roles in lsao_pass.GPU_ROLES.values())


def test_generated_blocks_match_the_gl_layout(ctx):
    # The driver's std140 size of each block equals the numpy mirror's.
    library = lsao_gl.ShaderLibrary(ctx)
    try:
        program = library.compute("core/gather.comp", ESTIMATOR=2)
        assert program["Frame"].size == FRAME.size and program["Lines"].size == LINES.size
    finally:
        library.release()


def test_block_packing_refuses_missing_and_unknown_fields():
    values = {name: 0 for name in LINES.dtype.names}
    assert len(LINES.pack(values)) == LINES.size
    with pytest.raises(KeyError, match="missing"):
        LINES.pack({k: v for k, v in values.items() if k != "u_total_lines"})
    with pytest.raises(KeyError, match="u_total_line"):
        LINES.pack(dict(values, u_total_line=3))


def test_a_uniform_the_program_lacks_is_an_error(ctx):
    library = lsao_gl.ShaderLibrary(ctx)
    try:
        program = library.compute("core/gather.comp", ESTIMATOR=2)
        with pytest.raises(KeyError, match="u_group_strid"):
            ComputePass._set(program, {"u_group_strid": 3})
    finally:
        library.release()


def test_shared_constants_reach_glsl():
    from lsao_gl.constants import SKY_LIMIT, glsl_defines
    from lsao_gl.shaders import expand
    source, _ = expand("core/sweep.comp", {"NORMALS": 0, "STACK_CAPACITY": 4, "OCCLUDERS": 1})
    assert f"#define SKY_LIMIT {SKY_LIMIT!r}" in source
    assert all(f"#define {k} {v}" in source for k, v in glsl_defines().items())
    # No shader restates them.
    body = "\n".join(line for line in source.splitlines() if not line.startswith("#define"))
    assert all(text not in body for text in ("e29", "e+29", "0.57735", "0.85", "65536"))


def test_readme_set_up_is_true(tmp_path):
    # The README's set-up: apt lines that work as root (containers, CI: `sudo` is not there) and,
    # with sudo, as a user, `apt-get update` first; the Python version setup.cfg requires; and
    # the missing-extra line as lsao prints it (its hint was `pip install 'lsao_gl[app]'`, and
    # the package is not on PyPI).
    import configparser
    import re
    readme = open(os.path.join(ROOT, "README.md")).read()
    apt = [line.split("#")[0].strip() for block in re.findall(r"```sh\n(.*?)```", readme, re.S)
           for line in block.splitlines() if "apt-get" in line.split("#")[0]]
    assert apt[0] == "apt-get update" and all(line.startswith("apt-get install -y ") for line in apt[1:]), apt
    assert "as root (a\ncontainer, CI), or with `sudo` in front of each line as a user" in readme
    config = configparser.ConfigParser()
    config.read(os.path.join(ROOT, "setup.cfg"))
    version = config["options"]["python_requires"].strip()
    assert version.startswith(">=") and f"Python {version[2:]} or newer" in readme
    assert "lsao_gl[" not in readme
    shown = next(line for line in readme.splitlines() if line.startswith("lsao bench: error: "))
    run = _without(tmp_path, "app", "bench")
    printed = run.stderr.strip().replace(ROOT, "/path/to/clone")
    same_python = lambda line: re.sub(r"\S+ -m pip", "PYTHON -m pip", line)
    assert same_python(printed) == same_python(shown), (printed, shown)
