import shutil

import numpy as np
import pytest

from lsao_gl.constants import glsl_defines
from lsao_gl.shaders import ShaderError, ShaderLibrary, expand, shader_dir


def _write(tmp_path, files):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    return tmp_path


MAIN = """#version 430
layout(local_size_x = 1) in;
#include "inc.glsl"
layout(std430, binding = 0) buffer B { float b[]; };
void main() { b[0] = helper() + float(VALUE); }
"""


def test_includes_and_defines(tmp_path):
    root = _write(tmp_path, {"main.comp": MAIN, "inc.glsl": "float helper() { return 1.0; }\n"})
    source, origin = expand("main.comp", {"VALUE": 3}, root)
    assert "#define VALUE 3" in source and "float helper()" in source and "#include" not in source
    header = source.splitlines()[1:len(glsl_defines()) + 2]
    assert "#define VALUE 3" in header and "#define SKY_Z 1e+30" in header   # right after #version
    assert origin[source.splitlines().index("float helper() { return 1.0; }")] == ("inc.glsl", 1)


def test_variants_are_compiled_once(ctx, tmp_path):
    root = _write(tmp_path, {"main.comp": MAIN, "inc.glsl": "float helper() { return 1.0; }\n"})
    lib = ShaderLibrary(ctx, root)
    a = lib.compute("main.comp", VALUE=1)
    assert lib.compute("main.comp", VALUE=1) is a
    assert lib.compute("main.comp", VALUE=2) is not a
    assert len(lib) == 2
    lib.release()
    assert len(lib) == 0


def test_compile_error_names_included_file_and_line(ctx, tmp_path):
    root = _write(tmp_path, {"main.comp": MAIN, "inc.glsl": "// helper\nfloat helper() { return undefined_name; }\n"})
    with pytest.raises(ShaderError) as info:
        ShaderLibrary(ctx, root).compute("main.comp", VALUE=1)
    assert info.value.file == "inc.glsl" and info.value.line == 2
    assert str(info.value).startswith("inc.glsl:2:")


def test_missing_include(tmp_path):
    root = _write(tmp_path, {"main.comp": MAIN})
    with pytest.raises(ShaderError, match="inc.glsl"):
        expand("main.comp", {}, root)


def test_shipped_shaders_compile(ctx):
    lib = ShaderLibrary(ctx)
    for name in ("core/linearize.comp", "core/sweep.comp", "core/gather.comp", "bench/memory_floor.comp"):
        for quadratic in (0, 1):
            lib.compute(name, FALLOFF_QUADRATIC=quadratic, LINEAR_DEPTH=0, USE_NORMALS=1, STACK_CAPACITY=16)
    lib.release()


FLOOR_DIV = """#version 430
layout(local_size_x = 64) in;
#include "core/lines.glsl"
layout(std430, binding = 4) buffer Cases { ivec4 cases[]; };   // (a, b, out near, out exact)
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(cases.length())) return;
    cases[i].z = floor_div_near(cases[i].x, cases[i].y);
    cases[i].w = floor_div(cases[i].x, cases[i].y);
}
"""


def test_float_estimated_floor_division_is_exact(ctx, tmp_path):
    # floor_div_near replaces integer division in the gather; it must agree with Python's
    # floor division wherever |a / b| < 2^21, including exact multiples and their neighbours.
    rng = np.random.default_rng(7)
    b = np.concatenate([np.arange(1, 9), [65536, 98304, 65536 * 8], rng.integers(1, 1 << 19, 200)])
    q = rng.integers(-(1 << 21) + 1, 1 << 21, (len(b), 8))
    limit = 1 << 30                                          # |a| of every use: well inside int
    q = np.clip(q, -limit // b[:, None] + 1, limit // b[:, None] - 1)
    a = (q * b[:, None])[..., None] + np.array([-1, 0, 1])   # multiples and their neighbours
    a = np.concatenate([a.reshape(len(b), -1), rng.integers(-limit, limit, (len(b), 8))], 1)
    bb = np.broadcast_to(b[:, None], a.shape)
    keep = np.abs(a // bb) < (1 << 21)
    cases = np.zeros((int(keep.sum()), 4), np.int32)
    cases[:, 0], cases[:, 1] = a[keep], bb[keep]
    root = tmp_path / "glsl"
    shutil.copytree(shader_dir(), root)
    (root / "t.comp").write_text(FLOOR_DIV)
    lib = ShaderLibrary(ctx, root)
    buf = ctx.buffer(cases.tobytes())
    try:
        buf.bind_to_storage_buffer(4)
        lib.compute("t.comp").run((len(cases) + 63) // 64)
        out = np.frombuffer(buf.read(), np.int32).reshape(-1, 4)
    finally:
        buf.release()
        lib.release()
    expected = cases[:, 0].astype(np.int64) // cases[:, 1]
    assert (out[:, 3] == expected).all()          # the integer version, as a check of the test
    assert (out[:, 2] == expected).all()


def test_no_program_binds_two_images_to_one_unit():
    """The image-unit table lets two names share a unit (the peers' AUX4 and BENT_NORMALS): no
    shipped program may declare both, or one image would silently overwrite the other."""
    import re
    from lsao_gl.constants import IMAGE_UNITS
    assert len(set(IMAGE_UNITS.values())) < len(IMAGE_UNITS)      # the sharing this test guards
    for path in sorted(shader_dir().rglob("*.comp")):
        name = path.relative_to(shader_dir()).as_posix()
        source, _ = expand(name, {})
        used = set(re.findall(r"binding\s*=\s*IMAGE_([A-Z0-9_]+)", source))
        units = [IMAGE_UNITS[u] for u in used]
        assert len(units) == len(set(units)), f"{name}: images {sorted(used)} share a unit"
