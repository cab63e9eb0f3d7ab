"""An existing-style moderngl app (its own shaders, its own framebuffer, pyrr matrices) that
gains ambient occlusion from lsao_gl. The lines marked `# + AO` are all it takes.

    python examples/minimal_app.py out.png          # with AO
    python examples/minimal_app.py out.png --no-ao  # as the app was before

It renders headless (EGL, no window) and writes only the PNG it is given.
"""
import sys
from pathlib import Path

import moderngl
import numpy as np
import pyrr
import trimesh
from PIL import Image

import lsao_gl  # + AO

VERTEX = """#version 430
uniform mat4 mvp;
uniform mat4 model_view;
in vec3 in_position;
in vec3 in_normal;
out vec3 normal;
void main() {
    normal = mat3(model_view) * in_normal;
    gl_Position = mvp * vec4(in_position, 1.0);
}"""
FRAGMENT = """#version 430
uniform sampler2D ao;      // + AO
uniform int use_ao;
uniform vec3 light;
in vec3 normal;
out vec4 colour;
void main() {
    float v = use_ao == 1 ? texelFetch(ao, ivec2(gl_FragCoord.xy), 0).r : 1.0;   // + AO
    vec3 n = normalize(normal);
    vec3 c = vec3(0.8) * (0.6 * v + 0.5 * max(dot(n, light), 0.0));
    colour = vec4(pow(c, vec3(1.0 / 2.2)), 1.0);
}"""


def scene_mesh() -> trimesh.Trimesh:
    parts = [trimesh.creation.box(extents=(8, 0.2, 8), transform=pyrr.matrix44.create_from_translation((0, -0.1, 0)).T)]
    for x, z, s in ((-1.5, 0, 1.0), (1.0, -0.5, 1.4), (0.2, 1.4, 0.7)):
        parts.append(trimesh.creation.box(extents=(s, s, s), transform=pyrr.matrix44.create_from_translation((x, s / 2, z)).T))
    parts.append(trimesh.creation.icosphere(subdivisions=3, radius=0.5).apply_translation((-0.4, 0.5, 1.0)))
    mesh = trimesh.util.concatenate(parts)
    return trimesh.Trimesh(mesh.vertices[mesh.faces].reshape(-1, 3), np.arange(len(mesh.faces) * 3).reshape(-1, 3),
                           vertex_normals=np.repeat(mesh.face_normals, 3, axis=0), process=False)


def main(out=None, use_ao=True, size=(640, 400)):
    """Render one frame; save it to ``out`` (a PNG path) when given; return its pixels."""
    ctx = moderngl.create_standalone_context(backend="egl", require=430)
    mesh = scene_mesh()
    data = np.hstack([mesh.vertices, mesh.vertex_normals]).astype("f4")
    prog = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
    vao = ctx.vertex_array(prog, [(ctx.buffer(data.tobytes()), "3f 3f", "in_position", "in_normal")])
    colour = ctx.texture(size, 4)
    depth = ctx.depth_texture(size)
    fbo = ctx.framebuffer([colour], depth)

    proj = pyrr.matrix44.create_perspective_projection(50.0, size[0] / size[1], 0.5, 30.0, dtype="f4")
    view = pyrr.matrix44.create_look_at((4.0, 3.5, 5.0), (0.0, 0.3, 0.0), (0.0, 1.0, 0.0), dtype="f4")
    prog["mvp"].write(view @ proj)          # pyrr's row-vector order
    prog["model_view"].write(view)
    light = pyrr.vector.normalise(pyrr.matrix33.create_from_matrix44(view).T @ np.array([0.4, 1.0, 0.3]))
    prog["light"].value = tuple(light)

    # The app's usual depth pre-pass / G-buffer: here one depth-only draw into its own FBO.
    fbo.use()
    ctx.enable(moderngl.DEPTH_TEST)
    fbo.clear(0.6, 0.7, 0.8, 1.0, depth=1.0)
    ctx.color_mask = False, False, False, False
    prog["use_ao"].value = 0
    vao.render()
    ctx.color_mask = True, True, True, True

    if use_ao:
        ao = lsao_gl.LSAOPass(ctx, size, radius=1.0)          # + AO (once)
        ao.run(depth, proj).use(1)                           # + AO (per frame): pyrr's matrix as is
        prog["ao"].value = 1                                 # + AO
        prog["use_ao"].value = 1

    fbo.use()
    ctx.depth_func = "<="
    vao.render()
    pixels = np.frombuffer(colour.read(), np.uint8).reshape(size[1], size[0], 4)[::-1, :, :3]
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)   # out/app.png on a fresh clone
        Image.fromarray(pixels).save(out)
    if use_ao:
        ao.release()                                         # + AO
    return pixels


if __name__ == "__main__":
    paths = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(paths) != 1:
        sys.exit("usage: python examples/minimal_app.py OUT.png [--no-ao]")
    main(paths[0], use_ao="--no-ao" not in sys.argv)
