"""docs/images/textured_ao.png: a textured scene made here (tiles, crates, a striped column,
written as one GLB to a temporary folder) rendered with AO by ``lsao render``.

    python docs/scripts/textured_ao.py docs/images/textured_ao.png [MODE]   (MODE: lit, split, ao, ...)
"""
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image, ImageDraw


def tiles(size=256, n=4):
    image = Image.new("RGB", (size, size), (120, 112, 104))
    draw = ImageDraw.Draw(image)
    step = size // n
    rng = np.random.default_rng(1)
    for i in range(n):
        for j in range(n):
            tone = (196, 170, 140) if (i + j) % 2 else (150, 84, 62)
            tone = tuple(int(c * rng.uniform(0.9, 1.05)) for c in tone)
            draw.rectangle([i * step + 3, j * step + 3, (i + 1) * step - 4, (j + 1) * step - 4], fill=tone)
    return image


def planks(size=128):
    image = Image.new("RGB", (size, size), (150, 100, 55))
    draw = ImageDraw.Draw(image)
    for k in range(0, size, size // 4):
        draw.rectangle([0, k, size, k + 2], fill=(80, 50, 25))
    draw.rectangle([0, 0, size - 1, size - 1], outline=(70, 45, 20), width=6)
    draw.line([0, 0, size, size], fill=(95, 62, 30), width=8)
    return image


def stripes(size=128):
    image = Image.new("RGB", (size, size), (225, 225, 215))
    draw = ImageDraw.Draw(image)
    for k in range(0, size, size // 8):
        draw.rectangle([k, 0, k + size // 16, size], fill=(40, 80, 150))
    return image


def quad_box(extents, centre):
    """A box of 24 vertices (each face its own uv square)."""
    ex, ey, ez = np.asarray(extents) / 2
    faces = [((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)), ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
             ((0, -1, 0), (1, 0, 0), (0, 0, 1)), ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0))]
    v, uv, f = [], [], []
    for n, u, w in faces:
        n, u, w = (np.asarray(a, float) for a in (n, u, w))
        base = len(v)
        for a, b in ((0, 0), (1, 0), (1, 1), (0, 1)):
            v.append(centre + np.array([ex, ey, ez]) * (n + (2 * a - 1) * u + (2 * b - 1) * w))
            uv.append((a, b))
        f += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.array(v), np.array(f), np.array(uv, float)


def column(radius, height, centre, sections=48):
    angle = np.linspace(0, 2 * np.pi, sections + 1)
    v, uv, f = [], [], []
    for i, a in enumerate(angle):
        for k, y in enumerate((0.0, height)):
            v.append(centre + np.array([radius * np.cos(a), y, radius * np.sin(a)]))
            uv.append((i / sections, k))
    for i in range(sections):
        a, b, c, d = 2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1
        f += [(a, c, b), (a, d, c)]
    top = len(v)                  # a cap: a fan about the top centre, all of it in a white stripe
    v += [centre + np.array([0.0, height, 0.0])] + [v[2 * i + 1] for i in range(sections + 1)]
    uv += [(0.09, 0.5)] * (sections + 2)
    f += [(top, top + i + 2, top + i + 1) for i in range(sections)]
    return np.array(v), np.array(f), np.array(uv, float)


def textured(parts_image):
    v, f, uv, image = parts_image
    return trimesh.Trimesh(v, f, visual=trimesh.visual.TextureVisuals(uv=uv, image=image), process=False)


def main(out: str, mode: str = "lit") -> int:
    floor_v = np.array([[-4, 0, -4], [4, 0, -4], [4, 0, 4], [-4, 0, 4]], float)
    floor = textured((floor_v, np.array([[0, 2, 1], [0, 3, 2]]), np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float),
                      tiles()))
    scene = trimesh.Scene()
    scene.add_geometry(floor, "floor")
    crate = planks()
    for name, extents, centre in (("crate_a", (1.2, 1.2, 1.2), (-0.9, 0.6, 0.2)),
                                  ("crate_b", (0.8, 0.8, 0.8), (-0.75, 1.6, 0.35)),
                                  ("crate_c", (0.9, 0.9, 0.9), (0.55, 0.45, 0.9))):
        scene.add_geometry(textured((*quad_box(extents, np.array(centre)), crate)), name)
    scene.add_geometry(textured((*column(0.35, 2.6, np.array([1.1, 0.0, -0.9])), stripes())), "column")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "textured.glb"
        scene.export(str(path))
        return subprocess.call([sys.executable, "-m", "lsao_gl.cli", "render", str(path), "--size", "960x540",
                                "--yaw", "35", "--pitch", "30", "--zoom", "1.1", "--mode", mode, "--quiet", "--out", out])


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]) if len(sys.argv) > 1 else main("textured_ao.png"))
