"""Scenes: meshes loaded through trimesh or built in code, and the camera that frames them."""
from .camera import Camera
from .courtyard import courtyard
from .mesh import Scene, SceneError, load_scene

__all__ = ["Camera", "courtyard", "Scene", "SceneError", "load_scene"]
