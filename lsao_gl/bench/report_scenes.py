"""The accuracy report's scenes: the built-in courtyard, a bunny on a plane and the Cornell box
from ../shared/scenes, Keenan Crane's "Spot" on a plane from the public-scenes folder (each left
out when absent, with the reason), and a crease-and-stairs test built in code; each with the
camera the report uses.

The public-scenes folder is ``$LSAO_PUBLIC_SCENES``, else ``../public_scenes`` beside the
checkout. It holds ``spot_triangulated.obj`` from Keenan Crane's 3D model repository ("Spot",
released into the public domain by its author; the archive ``spot.zip`` of
alecjacobson/common-3d-test-models carries the same file and its README). Nothing of it is
part of this package."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..render.camera import Camera
from ..render.courtyard import courtyard
from ..render.mesh import Scene, load_scene


def _shared_scenes() -> Path:
    """../shared/scenes beside the checkout (source tree), or beside the working directory
    (an installed package run from the checkout)."""
    for root in (Path(__file__).resolve().parents[3], Path.cwd().resolve().parent):
        if (root / "shared" / "scenes").is_dir():
            return root / "shared" / "scenes"
    return Path(__file__).resolve().parents[3] / "shared" / "scenes"


SHARED = _shared_scenes()
PUBLIC_ENV = "LSAO_PUBLIC_SCENES"
SPOT = "spot_triangulated.obj"


def public_scenes() -> Path:
    """Where the public scenes are looked for (see the module's docstring)."""
    if os.environ.get(PUBLIC_ENV):
        return Path(os.environ[PUBLIC_ENV])
    return SHARED.parent.parent / "public_scenes"


def _crease_stairs() -> Scene:
    import trimesh.creation as tc
    parts = [(m.vertices, m.faces, None, None) for m in (
        tc.box(extents=(12, 0.2, 12), transform=_t(0, -0.1, 0)), tc.box(extents=(12, 6, 0.3), transform=_t(0, 3, -6)),
        tc.box(extents=(0.3, 6, 12), transform=_t(-6, 3, 0)))]
    for i in range(6):
        parts.append((*_mesh(tc.box(extents=(4, 0.3 * (i + 1), 0.6), transform=_t(2.5, 0.15 * (i + 1), -2 - 0.6 * i))),
                      None, None))
    return Scene.from_meshes(parts, name="crease_stairs")


def spheres_on_floor() -> tuple:
    """(name, scene, camera) of the curved scene: 24 spheres of radii 0.15 to 1.2 resting on a
    floor before a wall (fixed seed), seen from about 25 degrees above the floor."""
    import trimesh.creation as tc
    rng = np.random.default_rng(7)
    parts = [(m.vertices, m.faces, None, None) for m in (
        tc.box(extents=(14, 0.2, 10), transform=_t(0, -0.1, 0)), tc.box(extents=(14, 5, 0.3), transform=_t(0, 2.5, -5)))]
    for _ in range(24):
        r = float(rng.uniform(0.15, 1.2))
        x, z = rng.uniform(-5.5, 5.5), rng.uniform(-4.2, 3.5)
        parts.append((*_mesh(tc.icosphere(subdivisions=3, radius=r)), None, None))
        parts[-1] = (parts[-1][0] + np.array([x, r, z]), *parts[-1][1:])
    scene = Scene.from_meshes(parts, name="spheres_on_floor")
    cam = Camera.framing(scene.bounds, yaw=10, pitch=25)
    cam.zoom(0.42)
    return "spheres_on_floor", scene, cam


def _bunny_on_plane() -> Scene | None:
    return _on_plane(SHARED / "bunny.obj", "bunny_on_plane")


def _on_plane(path: Path, name: str) -> Scene | None:
    """The mesh at ``path`` standing on a thin ground slab four times its size; None if absent."""
    if not path.exists():
        return None
    bunny = load_scene(path)
    lo, hi = bunny.bounds
    size = float(np.max(hi - lo))
    import trimesh.creation as tc
    ground = tc.box(extents=(size * 4, size * 0.02, size * 4), transform=_t((lo[0] + hi[0]) / 2, lo[1] - size * 0.01,
                                                                            (lo[2] + hi[2]) / 2))
    parts = [(bunny.positions.reshape(-1, 3), np.arange(len(bunny.positions)).reshape(-1, 3), None, bunny.normals),
             (ground.vertices, ground.faces, None, None)]
    return Scene.from_meshes(parts, name=name)


def _t(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def _mesh(m):
    return m.vertices, m.faces


def report_scenes() -> list:
    """(name, scene, camera) of the report's scenes; shared and public ones are left out when
    absent (:func:`left_out` says which and why)."""
    out = []
    yard = courtyard()
    cam = Camera.framing(yard.bounds, yaw=30, pitch=25)
    cam.zoom(0.65)
    out.append(("courtyard", yard, cam))
    bunny = _bunny_on_plane()
    if bunny is not None:
        lo, hi = bunny.bounds
        cam = Camera.framing(bunny.bounds, yaw=20, pitch=20)
        cam.zoom(0.35)
        out.append(("bunny_on_plane", bunny, cam))
    cornell = SHARED / "CornellBox-Original.obj"
    if cornell.exists():
        box = load_scene(cornell)
        cam = Camera.framing(box.bounds, yaw=0, pitch=0)
        cam.zoom(0.8)
        out.append(("cornell_box", box, cam))
    spot = _on_plane(public_scenes() / SPOT, "spot_on_plane")
    if spot is not None:
        cam = Camera.framing(spot.bounds, yaw=60, pitch=25)
        cam.zoom(0.25)
        out.append(("spot_on_plane", spot, cam))
    stairs = _crease_stairs()
    cam = Camera.framing(stairs.bounds, yaw=35, pitch=30)
    cam.zoom(0.6)
    out.append(("crease_stairs", stairs, cam))
    return out


def left_out() -> list:
    """(scene, reason) for each report scene whose file is absent."""
    wanted = [("bunny_on_plane", SHARED / "bunny.obj"), ("cornell_box", SHARED / "CornellBox-Original.obj"),
              ("spot_on_plane", public_scenes() / SPOT)]
    return [(name, f"{path} not found") for name, path in wanted if not path.exists()]
