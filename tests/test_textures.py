"""Base-colour textures: an OBJ's map_Kd and a glTF's baseColorTexture are drawn (sRGB-decoded,
times the base colour), the right way up."""
import numpy as np
import pytest

from lsao_gl.render import Camera, load_scene
from lsao_gl.render.renderer import Renderer

RED, GREEN = (230, 40, 30), (20, 200, 60)     # sRGB codes of the checker's two cells
CELLS = 8


def _srgb_decode(code):
    c = np.asarray(code, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def write_checker_obj(folder):
    """A 2x2 quad on y = 0 with an 8x8 checker texture; uv (0, 0) at world (-1, 0, -1), where
    the image's bottom-left cell (red) is."""
    from PIL import Image
    cells = np.indices((CELLS, CELLS)).sum(0) % 2          # image rows top-down: row 0, col 0 -> 0 (green)
    image = np.where(cells[..., None] == 1, RED, GREEN).astype(np.uint8)
    Image.fromarray(image).resize((64, 64), Image.NEAREST).save(folder / "checker.png")
    (folder / "quad.mtl").write_text("newmtl checker\nKd 1 1 1\nmap_Kd checker.png\n")
    (folder / "quad.obj").write_text("mtllib quad.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n"
                                     "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl checker\n"
                                     "f 1/1/1 4/4/1 3/3/1 2/2/1\n")
    return folder / "quad.obj"


def _albedo_from_above(ctx, path, size=(96, 96)):
    scene = load_scene(path)
    camera = Camera.for_scene(scene, 1.0, yaw=0.0, pitch=89.0)     # from above, the quad fitting the image
    renderer = Renderer(ctx, scene, size)
    try:
        renderer.render(camera, "lit_no_ao")
        albedo = np.frombuffer(renderer.gbuffer.albedo.read(), np.uint8).reshape(size[1], size[0], 4)[..., :3] / 255.0
        lit = renderer.read()
    finally:
        renderer.release()
    # the texel of world point p, for telling which way up the texture is
    clip = camera.projection(1.0) @ camera.view()

    def pixel_of(p):
        c = clip @ np.array([*p, 1.0])
        return tuple(int((c[i] / c[3] * 0.5 + 0.5) * size[i]) for i in (0, 1))
    return scene, albedo, lit, pixel_of


@pytest.mark.parametrize("kind", ["obj", "glb"])
def test_a_checker_textured_quad_comes_out_checkered(ctx, tmp_path, kind):
    path = write_checker_obj(tmp_path)
    if kind == "glb":
        import trimesh
        trimesh.load(str(path), force="scene", process=False).export(str(tmp_path / "quad.glb"))
        path = tmp_path / "quad.glb"
    scene, albedo, lit, pixel_of = _albedo_from_above(ctx, path)
    assert len(scene.textures) == 1 and scene.uvs is not None
    red, green = _srgb_decode(RED), _srgb_decode(GREEN)
    quad = albedo.max(axis=-1) > 0                     # the G-buffer's albedo is cleared to 0
    reddish = quad & (albedo[..., 0] > albedo[..., 1])
    near_red = np.abs(albedo - red).max(axis=-1) < 0.02          # the cells' linear (decoded) colours
    near_green = np.abs(albedo - green).max(axis=-1) < 0.02
    # most of the quad is one of the two colours (the rest: the filtered seams between cells),
    # about half each (measured: 75 % pure, half red)
    assert quad.mean() > 0.5 and (near_red | near_green)[quad].mean() > 0.6
    assert 0.4 < reddish.sum() / quad.sum() < 0.6
    # 8 cells across: a row through the middle changes colour 7 times
    middle = albedo.shape[0] // 2
    inside = np.nonzero(quad[middle])[0]
    assert np.count_nonzero(np.diff(reddish[middle, inside[0]:inside[-1] + 1].astype(int))) == CELLS - 1
    # the right way up: uv (0, 0), world (-1, 0, -1), is the image's bottom-left (red) cell
    x, y = pixel_of((-0.9, 0.0, -0.9))
    assert near_red[y, x], albedo[y, x]
    x, y = pixel_of((-0.9, 0.0, 0.9))           # uv (0, 1): the top-left cell, green
    assert near_green[y, x], albedo[y, x]
    x, y = pixel_of((-0.9 + 0.25, 0.0, 0.9))    # the cell right of it: red again
    assert near_red[y, x], albedo[y, x]
    # and the lit image shows it: reddish where the albedo is red
    assert (lit[near_red][:, 0] > 2 * lit[near_red][:, 1]).mean() > 0.95
    assert (lit[near_green][:, 1] > 2 * lit[near_green][:, 0]).mean() > 0.95


def test_untextured_scenes_draw_one_range(tmp_path):
    import trimesh
    trimesh.creation.box().export(str(tmp_path / "box.obj"))
    scene = load_scene(tmp_path / "box.obj")
    assert scene.textures == () and scene.uvs is None and scene.texture_draws == ((0, len(scene.positions), -1),)


def test_faces_without_coordinates_keep_the_texture_of_the_others(ctx, tmp_path):
    # One material with a map_Kd, a quad with texture coordinates and a quad without: trimesh
    # dropped the coordinates of the whole mesh, so neither was textured and nothing said so.
    # The quad with coordinates is drawn checkered, the other in the material's Kd (white).
    path = write_checker_obj(tmp_path)
    path.write_text("mtllib quad.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n"
                    "v 1.5 0 -1\nv 3.5 0 -1\nv 3.5 0 1\nv 1.5 0 1\n"
                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl checker\n"
                    "f 1/1/1 4/4/1 3/3/1 2/2/1\nf 5//1 8//1 7//1 6//1\n")
    scene, albedo, lit, pixel_of = _albedo_from_above(ctx, path, size=(128, 128))   # square: its camera
    assert len(scene.textures) == 1 and scene.warnings == ()
    drawn = {t: sum(count for _, count, texture in scene.draws if texture == t) for t in (0, -1)}
    assert drawn == {0: 6, -1: 6}                       # two triangles textured, two in their colour
    red, green = _srgb_decode(RED), _srgb_decode(GREEN)

    def cells(corner_a, corner_b):
        (xa, ya), (xb, yb) = pixel_of(corner_a), pixel_of(corner_b)
        return albedo[min(ya, yb) + 3:max(ya, yb) - 3, min(xa, xb) + 3:max(xa, xb) - 3].reshape(-1, 3)

    textured, bare = cells((-1, 0, -1), (1, 0, 1)), cells((1.5, 0, -1), (3.5, 0, 1))
    assert len(textured) > 500 and len(bare) > 500
    near = lambda values, colour: np.abs(values - colour).max(axis=1) < 0.03
    # the checker: about half red, half green cells, filtered seams between them (measured at this
    # scale: 0.46 reddish, 0.40 greenish; 0.56 within 0.03 of a cell's colour)
    reddish, greenish = textured[:, 0] > 2 * textured[:, 1], textured[:, 1] > 2 * textured[:, 0]
    assert 0.3 < reddish.mean() < 0.65 and 0.3 < greenish.mean() < 0.65 and (reddish | greenish).mean() > 0.75
    assert (near(textured, red) | near(textured, green)).mean() > 0.4
    assert near(bare, (1.0, 1.0, 1.0)).all()                                           # Kd 1 1 1, untextured
