"""The package's shape: the core imports moderngl and numpy only, each optional part names its
extra when missing, and the host/GPU contract (settings roles, uniform blocks, strict uniforms)."""
import dataclasses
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
    assert f"needs the [{extra}] extra" in last and "trimesh" in last and f"lsao_gl[{extra}]" in last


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
