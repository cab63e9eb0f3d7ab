"""--ground: a plane under the scene's lowest point, sized to the objects, that changes neither
the framing nor the default radius, and gives a floating model its contact occlusion."""
import numpy as np
import trimesh

from lsao_gl import cli
from lsao_gl.render import load_scene
from lsao_gl.render.image_io import load_exr
from lsao_gl.render.mesh import GROUND_SCALE


def _floating_bunny_stand_in(path):
    """A sphere resting on nothing (its lowest point at y = 0.2), off the origin."""
    trimesh.creation.icosphere(subdivisions=3, radius=0.5).apply_translation((2.0, 0.7, -1.0)).export(str(path))
    return path


def test_the_ground_lies_under_the_lowest_point_sized_to_the_objects(tmp_path):
    scene = load_scene(_floating_bunny_stand_in(tmp_path / "ball.obj"))
    grounded = scene.with_ground()
    lo, hi = scene.bounds
    added = grounded.positions[len(scene.positions):]
    assert len(added) == 6 and np.allclose(added[:, 1], lo[1])                     # two triangles at the lowest y
    assert np.allclose(added[:, [0, 2]].min(axis=0), (2.0 - 1.5 * 1.0, -1.0 - 1.5 * 1.0), atol=2e-3)
    extent = added.max(axis=0) - added.min(axis=0)
    assert np.allclose(extent[[0, 2]], GROUND_SCALE * (hi - lo)[[0, 2]].max(), rtol=1e-5)
    assert np.allclose(grounded.normals[len(scene.normals):], (0.0, 1.0, 0.0))
    # flat: the objects' box, hence the camera's framing and the default radius, stay the same
    assert np.array_equal(grounded.object_bounds, scene.object_bounds)
    assert grounded.default_radius == scene.default_radius


def test_cli_ground_gives_a_floating_model_contact_occlusion(tmp_path, ctx):
    ball = _floating_bunny_stand_in(tmp_path / "ball.obj")
    argv = ["render", str(ball), "--size", "96x72", "--quiet", "--mode", "ao", "--pitch", "10"]
    assert cli.main([*argv, "--out", str(tmp_path / "free.exr")]) == 0
    assert cli.main([*argv, "--ground", "--out", str(tmp_path / "ground.exr")]) == 0
    free, ground = load_exr(tmp_path / "free.exr")["AO"], load_exr(tmp_path / "ground.exr")["AO"]
    # the ball alone is nearly unoccluded; on the ground its contact darkens (measured at 96x72:
    # min 0.992 -> 0.80, a ring round the contact)
    assert free.min() > 0.9 and ground.min() < 0.85
    assert (ground < 0.9).sum() > 20 * max(1, (free < 0.9).sum())
