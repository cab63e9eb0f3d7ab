"""The scene loader: procedural OBJ/GLB files, the shared scenes, and every bad-file case."""
import os
import time

import numpy as np
import pytest
import trimesh

from lsao_gl.render import Camera, SceneError, courtyard, load_scene
from lsao_gl.render.mesh import Scene

SHARED = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "scenes")


def test_obj_without_normals_gets_smooth_and_crease_normals(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=2.0)
    box = trimesh.creation.box(extents=(1, 1, 1))
    box.apply_translation((5, 0, 0))
    path = tmp_path / "two.obj"
    trimesh.Scene([sphere, box]).export(str(path), include_normals=False)
    scene = load_scene(path)
    assert scene.triangle_count == len(sphere.faces) + len(box.faces)
    p, n = scene.positions.astype(float), scene.normals.astype(float)
    on_sphere = np.linalg.norm(p, axis=1) < 2.5
    radial = p[on_sphere] / np.linalg.norm(p[on_sphere], axis=1, keepdims=True)
    assert np.mean(np.sum(radial * n[on_sphere], axis=1)) > 0.99         # smooth on the sphere
    box_n = n[~on_sphere]
    assert np.allclose(np.abs(box_n).max(axis=1), 1.0, atol=1e-5)        # hard edges on the box


def test_glb_node_transforms_and_colours_are_kept(tmp_path):
    box = trimesh.creation.box(extents=(1, 1, 1))
    material = trimesh.visual.material.PBRMaterial(baseColorFactor=[255, 0, 0, 255])
    box.visual = trimesh.visual.TextureVisuals(material=material)
    scene = trimesh.Scene()
    transform = np.eye(4)
    transform[:3, 3] = (10, 0, 0)
    scene.add_geometry(box, transform=transform)
    path = tmp_path / "moved.glb"
    scene.export(str(path))
    loaded = load_scene(path)
    assert np.allclose(loaded.bounds, [[9.5, -0.5, -0.5], [10.5, 0.5, 0.5]], atol=1e-5)
    assert np.allclose(loaded.colours[0], (1.0, 0.0, 0.0), atol=0.02)


def test_normals_are_fast_for_a_million_triangles():
    mesh = trimesh.creation.icosphere(subdivisions=8)    # 1.3M triangles
    start = time.perf_counter()
    scene = Scene.from_meshes([(mesh.vertices, mesh.faces, None, None)])
    assert time.perf_counter() - start < 20.0            # seconds, not minutes (measured ~1 s here)
    assert scene.triangle_count == len(mesh.faces)


def test_normals_match_the_angle_weighted_definition():
    # An independent per-vertex loop on a small mesh: the sum of face normals weighted by the
    # corner angle, normalised; a face whose normal turns more than the crease angle keeps its own.
    from lsao_gl.render.mesh import CREASE_ANGLE, _corner_normals
    mesh = trimesh.creation.icosphere(subdivisions=1)
    mesh = trimesh.util.concatenate([mesh, trimesh.creation.box(extents=(1, 2, 3)).apply_translation((3, 0, 0))])
    v, f = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces)
    expect = np.zeros((len(f), 3, 3))
    sums = np.zeros_like(v)
    face_n = []
    for face in f:
        n = np.cross(v[face[1]] - v[face[0]], v[face[2]] - v[face[0]])
        face_n.append(n / np.linalg.norm(n))
        for k in range(3):
            a, b = v[face[(k + 1) % 3]] - v[face[k]], v[face[(k + 2) % 3]] - v[face[k]]
            sums[face[k]] += face_n[-1] * np.arccos(a @ b / np.linalg.norm(a) / np.linalg.norm(b))
    for i, face in enumerate(f):
        for k in range(3):
            smooth = sums[face[k]] / np.linalg.norm(sums[face[k]])
            expect[i, k] = smooth if smooth @ face_n[i] >= np.cos(np.radians(CREASE_ANGLE)) else face_n[i]
    assert np.abs(_corner_normals(v, f) - expect).max() < 1e-5


def test_default_radius_follows_the_objects_not_a_large_ground():
    ball = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    ground = trimesh.creation.box(extents=(400, 0.5, 400)).apply_translation((0, -1.25, 0))
    plane = trimesh.Trimesh([[-200, -1, -200], [200, -1, -200], [200, -1, 200], [-200, -1, 200]], [[0, 1, 2], [0, 2, 3]])
    alone = Scene.from_meshes([(ball.vertices, ball.faces, None, None)])
    for floor in (ground, plane):
        scene = Scene.from_meshes([(ball.vertices, ball.faces, None, None), (floor.vertices, floor.faces, None, None)])
        assert scene.diagonal > 500                                   # the ground spans 400 units ...
        assert scene.default_radius == pytest.approx(alone.default_radius)   # ... the radius follows the ball
        assert np.allclose(scene.object_bounds, alone.bounds)
    assert alone.default_radius == pytest.approx(0.06 * alone.diagonal)
    # Flat parts alone are the scene's objects; a tall part beside the ground counts.
    only_ground = Scene.from_meshes([(plane.vertices, plane.faces, None, None)])
    assert only_ground.default_radius == pytest.approx(0.06 * only_ground.diagonal)
    tower = trimesh.creation.box(extents=(1, 50, 1))
    with_tower = Scene.from_meshes([(tower.vertices, tower.faces, None, None), (plane.vertices, plane.faces, None, None)])
    assert with_tower.default_radius == pytest.approx(0.06 * np.linalg.norm((1, 50, 1)))


def test_objects_of_an_obj_file_are_parts(tmp_path):
    # `o` objects load as separate parts, so a file's ground plane is told apart too
    ball = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    plane = trimesh.Trimesh([[-200, -1, -200], [200, -1, -200], [200, -1, 200], [-200, -1, 200]], [[0, 2, 1], [0, 3, 2]])
    path = tmp_path / "ball_on_ground.obj"
    trimesh.Scene({"ball": ball, "ground": plane}).export(str(path))
    scene = load_scene(path)
    assert len(scene.part_bounds) == 2 and scene.triangle_count == len(ball.faces) + 2
    assert scene.default_radius == pytest.approx(0.06 * np.linalg.norm([2, 2, 2]), rel=1e-3)


def test_camera_frames_the_objects_and_keeps_the_ground_in_depth_range():
    ball = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    plane = trimesh.Trimesh([[-200, -1, -200], [200, -1, -200], [200, -1, 200], [-200, -1, 200]], [[0, 1, 2], [0, 2, 3]])
    scene = Scene.from_meshes([(ball.vertices, ball.faces, None, None), (plane.vertices, plane.faces, None, None)])
    camera = Camera.for_scene(scene, 16 / 9)
    clip = camera.projection(16 / 9) @ camera.view() @ np.r_[np.zeros(3), 1.0]
    assert abs(clip[0] / clip[3]) < 0.01 and abs(clip[1] / clip[3]) < 0.01 and abs(clip[2] / clip[3]) < 1   # ball centred
    near, far = camera.clip_range()
    assert near < camera.distance - 1.0 and far > 200          # ball in front of the near plane, ground within far


@pytest.mark.parametrize("name, triangles", [("bunny.obj", 3674), ("CornellBox-Original.obj", 36)])
def test_shared_scenes(name, triangles):
    path = os.path.join(SHARED, name)
    if not os.path.exists(path):
        pytest.skip("../shared/scenes is absent")
    scene = load_scene(path)
    assert scene.triangle_count == triangles and np.isfinite(scene.normals).all()
    # the Cornell box names a material library that is not beside it: one warning line
    assert scene.warnings == ((f"{path}: material library scenes/CornellBox-Original.mtl not found: default "
                               "colours used",) if name.startswith("Cornell") else ())
    if name.startswith("Cornell"):
        # tab-separated vertices and relative indices: every wall must be there
        assert np.allclose(scene.bounds, [[-1.02, 0.0, -1.04], [1.0, 1.99, 0.99]], atol=1e-6)


@pytest.mark.parametrize("content, name, words", [
    (None, "missing.obj", "no such file"),
    (b"", "empty.obj", "empty"),
    (b"# only a comment\n", "comment.obj", "empty"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "bad_index.obj", "malformed"),
    (b"glTF\x02\x00\x00\x00garbage", "truncated.glb", "malformed"),
    (b"{not json", "broken.gltf", "malformed"),
    (b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "nan.obj", "not finite"),
    (bytes(range(256)) * 4, "noise.obj", "malformed"),
    (b"hello\nworld\n", "prose.obj", "malformed"),
    (b"solid x\nendsolid x\n", "scene.fbx", "unsupported extension"),
])
def test_bad_files_raise_scene_error(tmp_path, content, name, words):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert words in str(info.value) and name in str(info.value)


def test_directory_is_not_a_file(tmp_path):
    (tmp_path / "dir.obj").mkdir()
    with pytest.raises(SceneError, match="not a file"):
        load_scene(tmp_path / "dir.obj")


def test_courtyard_and_framing():
    scene = courtyard()
    assert scene.triangle_count > 2000 and np.isfinite(scene.positions).all()
    camera = Camera.framing(scene.bounds)
    near, far = camera.clip_range()
    assert 0 < near < far
    lo, hi = scene.bounds
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    clip = (camera.projection(16 / 9) @ camera.view() @ np.c_[corners, np.ones(8)].T).T
    ndc = clip[:, :3] / clip[:, 3:]
    assert (np.abs(ndc[:, 1]) <= 1.0).all() and (np.abs(ndc[:, 2]) <= 1.0).all()   # all in view, in depth range


@pytest.mark.parametrize("aspect", [16 / 9, 1.0, 0.5])
@pytest.mark.parametrize("view", [dict(), dict(yaw=90, pitch=-30), dict(pitch=89), dict(orthographic=True)],
                         ids=["default", "below", "top-down", "orthographic"])
def test_fit_shows_a_tall_object_whole_and_fills_the_image(aspect, view):
    """A tall thin object (Spot's proportions: the old 0.65 framing cut off its feet) fits
    whole, and tightly: some vertex reaches the margin."""
    from lsao_gl.render.camera import FIT_MARGIN

    post = trimesh.creation.box(extents=(0.6, 2.5, 0.3))
    scene = Scene.from_meshes([(post.vertices, post.faces, None, None)])
    camera = Camera.for_scene(scene, aspect, **view)
    corners = np.asarray(scene.positions)
    clip = (camera.projection(aspect) @ camera.view() @ np.c_[corners, np.ones(len(corners))].T).T
    ndc = clip[:, :3] / clip[:, 3:]
    reach = np.abs(ndc[:, :2]).max()
    assert reach <= 1.0 - FIT_MARGIN + 1e-6 and reach >= 1.0 - FIT_MARGIN - 1e-6
    assert (np.abs(ndc[:, 2]) <= 1.0).all()
