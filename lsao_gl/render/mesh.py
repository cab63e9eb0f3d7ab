"""Triangle scenes: loading (OBJ, glTF/GLB, PLY, STL through trimesh), node transforms baked
in, normals computed when missing, per-object base colours and base-colour textures (an OBJ's
``map_Kd``, a glTF's ``baseColorTexture``), and a ground to put under a floating model. World
space is right-handed, y up.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..constants import RADIUS_FRACTION

EXTENSIONS = (".obj", ".gltf", ".glb", ".ply", ".stl", ".off")
DEFAULT_COLOUR = (0.8, 0.8, 0.8)
CREASE_ANGLE = 40.0   # degrees: corners whose face turns more than this from the smooth normal get the face's


class SceneError(ValueError):
    """A scene file could not be used; the message names the file (as given) and the problem."""

    def __init__(self, path, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path, self.problem = path, problem


# A part whose height is below this fraction of its horizontal extent is flat and horizontal
# (a ground plane, a floor slab): it is left out of the bounds the camera frames.
FLAT_FRACTION = 0.02
# Positions are float32, and so are the camera's and the depth buffer's arithmetic: the courtyard
# scaled to 1e9 renders as at scale 1 (mean |dV| 3e-4), at 1e12 its projection is not invertible.
COORDINATE_LIMIT = 1e9


# The ground of with_ground: a square this many times the objects' larger horizontal extent.
GROUND_SCALE = 3.0

# The texture coordinate given to an OBJ's faces that have none, in a file where other faces have
# some: trimesh drops the coordinates of a whole mesh when some of its faces lack them (a textured
# material was drawn untextured, without a word). No file's coordinates are this far out; such
# faces are drawn in the material's colour, the others textured.
NO_UV = -1.0e7


@dataclass
class Scene:
    """Unindexed triangles: ``positions``, ``normals`` and ``colours`` are float32 (3T, 3),
    three rows per triangle, in world space. ``part_bounds`` (P, 2, 3): each part's
    (min, max), the parts as the file (or code) gave them. ``warnings``: one line each about
    what the file asked for and did not get (a missing material library, an unreadable
    texture); the scene is usable without it.

    Textures: ``textures`` holds base-colour images, uint8 (H, W, 4) RGBA, sRGB-encoded, row 0
    at the top (as image files store them); ``uvs`` float32 (3T, 2) their coordinates, (0, 0)
    the image's lower-left corner (OBJ's and trimesh's convention); ``draws`` the vertex ranges
    (first, count, texture index or -1 for none) that cover the triangles in order. A textured
    triangle's albedo is its colour (the glTF base-colour factor, the OBJ Kd) times the texture;
    a triangle of a textured part without coordinates (NaN in ``from_meshes``' uv) is drawn
    untextured, in its colour."""
    positions: np.ndarray
    normals: np.ndarray
    colours: np.ndarray
    name: str = "scene"
    part_bounds: np.ndarray | None = None
    warnings: tuple = ()
    uvs: np.ndarray | None = None
    textures: tuple = ()
    draws: tuple | None = None

    @property
    def triangle_count(self) -> int:
        return len(self.positions) // 3

    @property
    def bounds(self) -> np.ndarray:
        """(min, max) of every vertex: what must lie within the depth range."""
        return np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])

    @property
    def diagonal(self) -> float:
        """Length of the diagonal of :attr:`bounds`."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    @property
    def object_bounds(self) -> np.ndarray:
        """(min, max) of the scene's objects: every part except flat horizontal ones (height
        under FLAT_FRACTION of their width: ground planes, floor slabs), so that a large
        ground does not set the scale. A scene of flat parts only keeps them all."""
        if self.part_bounds is None or len(self.part_bounds) == 0:
            return self.bounds
        extent = self.part_bounds[:, 1] - self.part_bounds[:, 0]
        flat = extent[:, 1] <= FLAT_FRACTION * np.maximum(extent[:, 0], extent[:, 2])
        keep = self.part_bounds[~flat] if (~flat).any() else self.part_bounds
        return np.stack([keep[:, 0].min(axis=0), keep[:, 1].max(axis=0)])

    @property
    def default_radius(self) -> float:
        """An AO radius that suits what the camera frames: RADIUS_FRACTION (6 %) of the
        diagonal of :attr:`object_bounds`."""
        lo, hi = self.object_bounds
        return max(float(np.linalg.norm(hi - lo)) * RADIUS_FRACTION, 1e-6)

    def interleaved(self) -> bytes:
        """Vertex data for a buffer with layout ``3f 3f 3f 2f`` (position, normal, colour, uv)."""
        uvs = self.uvs if self.uvs is not None else np.zeros((len(self.positions), 2), np.float32)
        return np.ascontiguousarray(np.hstack([self.positions, self.normals, self.colours, uvs]), np.float32).tobytes()

    @property
    def texture_draws(self) -> tuple:
        """:attr:`draws`, or one untextured range of every vertex."""
        return self.draws if self.draws is not None else ((0, len(self.positions), -1),)

    def with_ground(self, colour=DEFAULT_COLOUR) -> "Scene":
        """This scene on a ground: a square facing up at the lowest point of the scene,
        GROUND_SCALE times the objects' larger horizontal extent, centred under them. Flat, so
        it changes neither :attr:`object_bounds` (the camera's framing) nor the default radius."""
        lo, hi = self.object_bounds
        half = 0.5 * GROUND_SCALE * max(float(hi[0] - lo[0]), float(hi[2] - lo[2]), 1e-6 * self.diagonal, 1e-30)
        cx, cz, y = 0.5 * (lo[0] + hi[0]), 0.5 * (lo[2] + hi[2]), float(self.bounds[0, 1])
        corners = np.array([[cx - half, y, cz - half], [cx + half, y, cz - half], [cx + half, y, cz + half],
                            [cx - half, y, cz + half]])
        up = np.tile([0.0, 1.0, 0.0], (4, 1))
        ground = Scene.from_meshes([(corners, [[0, 2, 1], [0, 3, 2]], colour, up)], name="ground")
        return Scene.joined([self, ground], name=self.name)

    @classmethod
    def joined(cls, scenes, name: str = "scene") -> "Scene":
        """One scene of several, their parts and textures kept apart."""
        offset, textures, draws = 0, [], []
        for scene in scenes:
            draws += [(first + offset, count, texture + len(textures) if texture >= 0 else -1)
                      for first, count, texture in scene.texture_draws]
            textures += list(scene.textures)
            offset += len(scene.positions)
        uvs = [s.uvs if s.uvs is not None else np.zeros((len(s.positions), 2), np.float32) for s in scenes]
        textured = any(s.uvs is not None for s in scenes)
        return cls(*(np.concatenate([getattr(s, a) for s in scenes]) for a in ("positions", "normals", "colours")),
                   name=name, part_bounds=np.concatenate([s.part_bounds if s.part_bounds is not None else s.bounds[None]
                                                         for s in scenes]),
                   uvs=np.concatenate(uvs) if textured else None, textures=tuple(textures),
                   draws=_merged(draws) if textured else None,
                   warnings=tuple(line for s in scenes for line in s.warnings))

    @classmethod
    def from_meshes(cls, parts, name: str = "scene", source=None, progress=None, warnings=()) -> "Scene":
        """``parts``: (vertices (V, 3), faces (F, 3), colour (3,) or None, normals (V, 3) or None),
        optionally followed by (uv (V, 2) or None, texture image (H, W, 4) uint8 or None).
        ``source`` names the scene in errors (default ``name``); ``progress(step)``, if given,
        is called before each part whose normals are computed. Raises SceneError when no
        triangle has an area (nothing would be visible)."""
        source = name if source is None else source
        pos, nrm, col, bounds, uvs, textures, draws = [], [], [], [], [], [], []
        for part in parts:
            vertices, faces, colour, normals = part[:4]
            uv, image = part[4:6] if len(part) > 4 else (None, None)
            vertices = np.asarray(vertices, np.float64)
            faces = np.asarray(faces, np.int64)
            if len(faces) == 0:
                continue
            if not np.isfinite(vertices).all():     # before any arithmetic on them: no numpy warnings
                raise SceneError(source, "vertex positions are not finite (NaN or inf)")
            peak = np.abs(vertices).max()
            if peak > COORDINATE_LIMIT:
                raise SceneError(source, f"vertex positions reach {peak:.3g}, beyond the +-{COORDINATE_LIMIT:.0e} "
                                         "that float32 rendering handles: scale the scene down")
            if faces.min() < 0 or faces.max() >= len(vertices):
                raise SceneError(source, "malformed file (a face refers to a vertex that does not exist)")
            corners = vertices[faces]                                   # (F, 3, 3)
            if normals is None or len(normals) != len(vertices):
                if progress is not None:
                    progress(f"normals of {len(faces)} triangles")
                n = _corner_normals(vertices, faces)
            else:
                n = np.asarray(normals, np.float64)[faces]
                n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-30)
            pos.append(corners.reshape(-1, 3))
            nrm.append(n.reshape(-1, 3))
            col.append(np.broadcast_to(np.asarray(colour if colour is not None else DEFAULT_COLOUR, np.float64),
                                       (len(faces) * 3, 3)))
            used = corners.reshape(-1, 3)
            bounds.append((used.min(axis=0), used.max(axis=0)))
            first = sum(len(p) for p in pos[:-1])
            face_uv = np.asarray(uv, np.float64)[faces] if uv is not None and image is not None and \
                len(uv) == len(vertices) else None
            # faces without coordinates (NaN) in a textured part: drawn in the part's colour
            bare = np.isnan(face_uv).any(axis=(1, 2)) if face_uv is not None else np.ones(len(faces), bool)
            if bare.all():
                uvs.append(np.zeros((len(faces) * 3, 2)))
                draws.append((first, len(faces) * 3, -1))
                continue
            texture = next((i for i, t in enumerate(textures) if t is image), len(textures))
            if texture == len(textures):
                textures.append(image)
            face_uv[bare] = 0.0
            uvs.append(face_uv.reshape(-1, 2))
            starts = np.concatenate([[0], np.flatnonzero(np.diff(bare)) + 1, [len(faces)]])   # runs of one kind
            draws += [(first + 3 * int(a), 3 * int(b - a), -1 if bare[a] else texture)
                      for a, b in zip(starts[:-1], starts[1:])]
        if not pos:
            raise SceneError(source, "the scene has no triangles")
        textured = bool(textures)
        scene = cls(*(np.concatenate(a).astype(np.float32) for a in (pos, nrm, col)), name=name,
                    part_bounds=np.asarray(bounds, np.float64), warnings=tuple(warnings),
                    uvs=np.concatenate(uvs).astype(np.float32) if textured else None,
                    textures=tuple(_rgba(t) for t in textures), draws=_merged(draws) if textured else None)
        if not scene.visible_triangles():
            raise SceneError(source, f"all {scene.triangle_count} triangles are degenerate (zero area in float32): "
                                     "nothing visible to render")
        return scene

    def visible_triangles(self) -> int:
        """How many triangles have a non-zero area as stored (float32)."""
        corners = self.positions.reshape(-1, 3, 3).astype(np.float64)
        cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        return int(np.count_nonzero(np.any(cross != 0.0, axis=1)))


def _merged(draws) -> tuple:
    """Neighbouring vertex ranges with the same texture as one range."""
    out = []
    for first, count, texture in draws:
        if out and out[-1][2] == texture and out[-1][0] + out[-1][1] == first:
            out[-1] = (out[-1][0], out[-1][1] + count, texture)
        else:
            out.append((first, count, texture))
    return tuple(out)


def _rgba(image) -> np.ndarray:
    """An image (PIL, or an array Pillow reads) as uint8 (H, W, 4) RGBA."""
    from PIL import Image

    if not hasattr(image, "convert"):
        image = Image.fromarray(np.asarray(image))
    return np.ascontiguousarray(np.asarray(image.convert("RGBA")), np.uint8)


def _texture_of(mesh):
    """(uv (V, 2), image) of a mesh's base-colour texture (a glTF baseColorTexture, an OBJ
    map_Kd), or (None, None)."""
    visual = getattr(mesh, "visual", None)
    try:
        uv = getattr(visual, "uv", None)
        material = getattr(visual, "material", None)
        if uv is None or material is None or len(uv) != len(mesh.vertices):
            return None, None
        image = getattr(material, "baseColorTexture", None)
        if image is None:
            image = getattr(material, "image", None)
        if image is None:
            return None, None
        uv = np.array(uv, np.float64)
        uv[(uv == NO_UV).all(axis=1)] = np.nan          # an OBJ face without coordinates (_uv_for_every_face)
        return uv, image
    except Exception:   # a malformed material: the part is drawn in its colour
        return None, None


def _corner_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Angle-weighted smooth vertex normals (independent of how faces are triangulated;
    accumulated with np.bincount, linear in the mesh size), except at corners whose face turns
    more than CREASE_ANGLE from the smooth normal: there the face normal, so boxes keep hard
    edges and smooth meshes stay smooth. Computed in float32 (what the scene stores), relative
    to the first vertex so that far-off geometry keeps its precision. Returns (F, 3, 3)."""
    v = (vertices - vertices[0]).astype(np.float32)
    c = v[faces]                                                         # (F, 3, 3)
    edges = c[:, [1, 2, 0]] - c                                          # edge k runs from corner k to k + 1
    e0, e1 = edges[:, 0], edges[:, 1]
    face_n = np.stack([e0[:, 1] * e1[:, 2] - e0[:, 2] * e1[:, 1], e0[:, 2] * e1[:, 0] - e0[:, 0] * e1[:, 2],
                       e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]], axis=-1)
    unit_face = face_n / np.maximum(np.sqrt(np.einsum("ij,ij->i", face_n, face_n)), 1e-30)[:, None]
    length = np.sqrt(np.einsum("fkj,fkj->fk", edges, edges))
    # corner k lies between edge k (outgoing) and edge k - 1 (incoming, reversed)
    cos = -np.einsum("fkj,fkj->fk", edges, edges[:, [2, 0, 1]]) / np.maximum(length * length[:, [2, 0, 1]], 1e-30)
    weights = np.arccos(np.clip(cos, -1.0, 1.0)).ravel()
    index = faces.ravel()
    smooth = np.stack([np.bincount(index, weights * np.repeat(unit_face[:, axis], 3), minlength=len(vertices))
                       for axis in range(3)], axis=-1).astype(np.float32)
    smooth /= np.maximum(np.sqrt(np.einsum("ij,ij->i", smooth, smooth)), 1e-30)[:, None]
    corner = smooth[faces]                                               # (F, 3, 3)
    crease = np.einsum("fkj,fj->fk", corner, unit_face) < math.cos(math.radians(CREASE_ANGLE))
    corner[crease] = np.broadcast_to(unit_face[:, None, :], corner.shape)[crease]
    return corner


def _colour_of(mesh):
    visual = getattr(mesh, "visual", None)
    try:
        if visual is None:
            return None
        if visual.kind == "texture" or hasattr(visual, "material"):
            material = getattr(visual, "material", None)
            factor = getattr(material, "baseColorFactor", None)
            if factor is not None:
                return np.asarray(factor, float)[:3] / (255.0 if np.max(factor) > 1.0 else 1.0)
            main = getattr(material, "main_color", None)
            if main is not None:
                return np.asarray(main, float)[:3] / 255.0
        if visual.kind in ("face", "vertex"):
            return np.asarray(visual.main_color, float)[:3] / 255.0
    except Exception:   # a malformed material keeps the default colour rather than failing the load
        return None
    return None


_BLANKS = re.compile(r"\t[ \t]*| [ \t]+")   # blanks other than a single space
_LEADING_BLANKS = re.compile(r"^[ \t]+", re.M)
_RELATIVE_INDEX = re.compile(r"\nf [^\n-]*-")   # a face line with a minus sign (literal prefix: fast)
# Statements of the OBJ format (and common extensions): a text file with none of them is not an OBJ.
_OBJ_KEYWORDS = {"v", "vt", "vn", "vp", "f", "l", "p", "o", "g", "s", "mtllib", "usemtl", "cstype", "deg", "curv",
                 "curv2", "surf", "parm", "trim", "hole", "end", "mg", "lod", "bevel", "c_interp", "d_interp", "shadow_obj",
                 "trace_obj", "ctech", "stech", "bmat", "step", "con", "sp", "call", "csh", "maplib", "usemap"}


def _normalised_obj(text: str) -> str:
    """trimesh 5.2 skips OBJ vertex lines separated by tabs (``v\t-0.24 1.98 -0.22``; the
    Cornell box has them) and then mis-reads faces. Re-space every line (regular expressions:
    a 1.3M-triangle file in a fraction of a second), and write relative indices
    (``f -4 -3 -2 -1``) as absolute ones, line by line only in files that have them."""
    if text[:1] in (" ", "\t") or "\n " in text or "\n\t" in text:
        text = _LEADING_BLANKS.sub("", text)
    if "\t" in text or "  " in text:
        text = _BLANKS.sub(" ", text)
    if not _RELATIVE_INDEX.search("\n" + text):
        return text if text.endswith("\n") else text + "\n"
    counts = {"v": 0, "vt": 0, "vn": 0}
    out = []
    for line in text.splitlines():
        tokens = line.split(" ")
        head = tokens[0]
        if head in counts:
            counts[head] += 1
        elif head == "f":
            corners = []
            for corner in tokens[1:]:
                fields = corner.split("/")
                for i, key in enumerate(("v", "vt", "vn")[:len(fields)]):
                    if fields[i].startswith("-"):
                        fields[i] = str(counts[key] + 1 + int(fields[i]))
                corners.append("/".join(fields))
            line = "f " + " ".join(corners)
        out.append(line)
    return "\n".join(out) + "\n"


# After _normalised_obj (single spaces, absolute indices, a final newline), on the text with a
# newline in front: a face line whose corners have no texture coordinate (``f 1 2 3``,
# ``f 1//1 2//2 3//3``: the whole line, and a quick test of its first corner), and one whose
# first corner has one. Each starts with a literal, which the regular expression engine finds
# fast (a pattern starting with ``^`` is tried at every character: 4 s on a 1.3M-triangle file).
_FACE_WITHOUT_UV = re.compile(r"\nf((?: -?\d+(?://-?\d+)?)+) ?(?=\r?\n)")
_FIRST_CORNER_WITHOUT_UV = re.compile(r"\nf [-\d]+[ \r\n]|\nf [-\d]+//")
_FACE_WITH_UV = re.compile(r"\nf -?\d+/-?\d")
_BASE_COLOUR_MAP = re.compile(r"^[ \t]*map_Kd[ \t]", re.M | re.I)


def _uv_for_every_face(text: str, folder: Path) -> str:
    """In a textured OBJ (a material library beside it with a ``map_Kd``) where some faces have
    texture coordinates and others none, give the others the coordinate NO_UV (one ``vt`` line
    appended), so that trimesh keeps the coordinates of the faces that have them (it dropped
    every coordinate of a mesh with a face lacking them, and the texture with them). Other
    files are returned as they are (a search of each face line, about 1 s for 1.3M triangles,
    only in textured files)."""
    padded = "\n" + text
    if "\nvt " not in padded or not any(_BASE_COLOUR_MAP.search(library.read_text(errors="replace"))
                                        for library in _libraries(folder, text)):
        return text
    if not _FIRST_CORNER_WITHOUT_UV.search(padded) or not _FACE_WITH_UV.search(padded):
        return text
    index = padded.count("\nvt ") + 1

    def with_uv(match) -> str:
        corners = []
        for corner in match.group(1).split():
            v, _, vn = corner.partition("//")
            corners.append(f"{v}/{index}/{vn}" if vn else f"{v}/{index}")
        return "\nf " + " ".join(corners)

    return _FACE_WITHOUT_UV.sub(with_uv, padded)[1:] + f"vt {NO_UV:.1f} {NO_UV:.1f}\n"


def _obj_text(shown: str, data: bytes) -> str:
    """The text of an OBJ file, or SceneError when the bytes are not OBJ text at all."""
    if b"\x00" in data:
        raise SceneError(shown, "malformed file: binary data, not OBJ text")
    text = data.decode("utf-8", errors="replace")
    head = text[:65536].splitlines()[:-1] or text.splitlines()   # whole lines from the start of the file
    statements = [line.split(None, 1)[0] for line in head if line.strip() and not line.lstrip().startswith("#")]
    if statements and not any(head in _OBJ_KEYWORDS for head in statements):
        raise SceneError(shown, "malformed file: no OBJ statements (v, f, ...) in it")
    return text


def load_scene(path, progress=None) -> Scene:
    """Load a scene file with every node transform applied. Raises :class:`SceneError`, which
    names the path as given. ``progress(step)``, if given, is called before each step (reading,
    parsing, normals of each part that has none)."""
    shown = os.fspath(path)
    path = Path(path)
    step = progress or (lambda text: None)
    if path.suffix.lower() not in EXTENSIONS:
        raise SceneError(shown, f"unsupported extension {path.suffix!r} (supported: {', '.join(EXTENSIONS)})")
    if not path.is_file():
        raise SceneError(shown, "no such file" if not path.exists() else "not a file")
    if path.stat().st_size == 0:
        raise SceneError(shown, "the file is empty")
    if path.suffix.lower() == ".gltf":
        _check_gltf_json(shown, path.read_bytes())
    import trimesh
    notes = []
    try:
        if path.suffix.lower() == ".obj":
            import io
            step(f"reading {path.name}")
            text = _uv_for_every_face(_normalised_obj(_obj_text(shown, path.read_bytes())), path.parent)
            notes = _material_warnings(shown, path.parent, text)
            step(f"parsing {path.name}")
            # split_objects: each `o` is its own part, so that a ground plane can be told apart
            loaded = trimesh.load(io.StringIO(text), file_type="obj", force="scene", process=False,
                                  split_objects=True,
                                  resolver=trimesh.resolvers.FilePathResolver(str(path.parent)))
        else:
            step(f"parsing {path.name}")
            loaded = trimesh.load(str(path), force="scene", process=False)
    except SceneError:
        raise
    except Exception as exc:   # trimesh raises many types for malformed files
        # (an ImportError here is a text decoder trimesh tries last on bytes that are no mesh)
        detail = f"not readable as {path.suffix.lower()}" if isinstance(exc, ImportError) else f"{type(exc).__name__}: {exc}"
        raise SceneError(shown, f"malformed or truncated file ({detail})") from None
    if loaded is None or loaded.is_empty:
        raise SceneError(shown, "the scene is empty (no triangles)")
    parts = []
    try:
        for node in loaded.graph.nodes_geometry:
            transform, geometry_name = loaded.graph[node]
            mesh = loaded.geometry[geometry_name]
            if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
                continue
            v = np.asarray(mesh.vertices, np.float64)
            if np.isfinite(v).all() and np.isfinite(transform).all():
                v = v @ transform[:3, :3].T + transform[:3, 3]
            else:
                raise SceneError(shown, "vertex positions are not finite (NaN or inf)")
            normals = None
            cached = getattr(mesh, "_cache", None)
            if cached is not None and "vertex_normals" in cached:
                # normals stored in the file: rotate them with the node (inverse transpose)
                normals = np.asarray(cached["vertex_normals"], np.float64) @ np.linalg.inv(transform[:3, :3])
            parts.append((v, mesh.faces, _colour_of(mesh), normals, *_texture_of(mesh)))
    except SceneError:
        raise
    except Exception as exc:
        raise SceneError(shown, f"unreadable geometry ({type(exc).__name__}: {exc})") from None
    return Scene.from_meshes(parts, name=path.name, source=shown, progress=progress, warnings=notes)


def _check_gltf_json(shown: str, data: bytes) -> None:
    """A .gltf file is JSON; trimesh, failing to parse it, looks for a file named model.gltf
    beside it and reports that one missing, a name the user never had."""
    import json
    try:
        json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise SceneError(shown, f"malformed file: not glTF JSON ({type(exc).__name__}: {exc})") from None


_MTLLIB = re.compile(r"^mtllib[ \t]+(.+?)[ \t]*$", re.M)
_TEXTURE_MAP = re.compile(r"^[ \t]*(?:map_\w+|bump|disp|decal|norm)[ \t]+(.+?)[ \t]*$", re.M | re.I)


def _material_warnings(shown: str, folder: Path, text: str) -> list:
    """One line per material library an OBJ names that is not there, and per texture of a
    library that cannot be read (trimesh only logs these at debug level): the scene then
    renders with default or base colours."""
    found = []
    for name in dict.fromkeys(_MTLLIB.findall(text)):
        library = _beside(folder, name)
        if library is None:
            found.append(f"{shown}: material library {name} not found: default colours used")
            continue
        mtl = library.read_text(errors="replace")
        for texture in dict.fromkeys(m.split()[-1] for m in _TEXTURE_MAP.findall(mtl)):
            image = _beside(library.parent, texture)
            problem = "no such file" if image is None else _image_problem(image)
            if problem:
                found.append(f"{shown}: texture {texture} (in {name}) cannot be read ({problem}): "
                             "the material's base colour is used")
    return found


def _libraries(folder: Path, text: str) -> list:
    """The material libraries an OBJ names that are there."""
    found = (_beside(folder, name) for name in dict.fromkeys(_MTLLIB.findall(text)))
    return [library for library in found if library is not None]


def _beside(folder: Path, name: str) -> Path | None:
    """The file ``name`` refers to, looked up as trimesh's resolver does (as given, without a
    leading slash, by its base name), or None."""
    for candidate in (name.strip(), name.strip().lstrip("/"), os.path.basename(name.strip())):
        if (folder / candidate).is_file():
            return folder / candidate
    return None


def _image_problem(path: Path) -> str | None:
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(path) as image:
            image.verify()
    except (OSError, UnidentifiedImageError, SyntaxError, ValueError) as exc:
        return str(exc) or type(exc).__name__
    return None
