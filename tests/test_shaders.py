import pytest

from lsao_gl.shaders import ShaderError, ShaderLibrary, expand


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
    assert source.splitlines()[1] == "#define VALUE 3"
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
    for name in ("linearize.comp", "sweep.comp", "gather.comp", "memory_floor.comp"):
        for quadratic in (0, 1):
            lib.compute(name, FALLOFF_QUADRATIC=quadratic, LINEAR_DEPTH=0, USE_NORMALS=1, STACK_CAPACITY=16)
    lib.release()
