"""std140 uniform blocks declared once in Python: the GLSL declaration is generated from the
same field list as the numpy dtype that fills the buffer, so the two cannot drift, and packing
a block refuses a missing or unknown field name."""
from __future__ import annotations

import numpy as np

# GLSL type -> (numpy base type, components); std140 aligns scalars to 4 and 2-vectors to 8.
_TYPES = {"float": ("<f4", 1), "int": ("<i4", 1), "vec2": ("<f4", 2), "ivec2": ("<i4", 2)}


class UniformBlock:
    """A std140 block of scalars and 2-vectors, bound at ``binding``.

    ``fields``: (glsl type, name, comment) in declaration order. ``include`` is the file name
    under which :class:`~lsao_gl.shaders.ShaderLibrary` serves the generated declaration."""

    def __init__(self, name: str, binding: int, fields, include: str) -> None:
        self.name, self.binding, self.include = name, binding, include
        self.fields = tuple(fields)
        names, formats, offsets, offset = [], [], [], 0
        for glsl_type, field, _ in self.fields:
            base, count = _TYPES[glsl_type]
            align = 4 * count
            offset = (offset + align - 1) // align * align
            names.append(field)
            formats.append((base, count) if count > 1 else base)
            offsets.append(offset)
            offset += 4 * count
        itemsize = (offset + 15) // 16 * 16
        self.dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": itemsize})

    @property
    def size(self) -> int:
        return self.dtype.itemsize

    def glsl(self) -> str:
        lines = [f"// Generated from lsao_gl ({self.name}): filled by UniformBlock.pack, std140.",
                 f"layout(std140, binding = {self.binding}) uniform {self.name} {{"]
        for glsl_type, field, comment in self.fields:
            lines.append(f"    {glsl_type} {field};" + (f"   // {comment}" if comment else ""))
        lines.append("};")
        return "\n".join(lines) + "\n"

    def pack(self, values: dict) -> bytes:
        """The block's bytes; every field must be given, and nothing else."""
        missing = set(self.dtype.names) - set(values)
        unknown = set(values) - set(self.dtype.names)
        if missing or unknown:
            raise KeyError(f"uniform block {self.name}: missing {sorted(missing)}, unknown {sorted(unknown)}")
        record = np.zeros((), self.dtype)
        for field, value in values.items():
            record[field] = value
        return record.tobytes()


from .constants import UNIFORM_BLOCKS  # noqa: E402

# What every pass reads per run: the projection (math convention, see lsao_gl.projection), the
# sizes and the falloff.
FRAME = UniformBlock("Frame", UNIFORM_BLOCKS["FRAME"], [
    ("vec2", "u_proj_scale", "(m00, m11)"),
    ("vec2", "u_proj_shear", "(m02, m12)   off-centre frusta"),
    ("vec2", "u_proj_offset", "(m03, m13)   off-centre orthographic"),
    ("vec2", "u_proj_z", "(m22, m23)"),
    ("vec2", "u_proj_w", "(m32, m33)   (-1, 0) perspective, (0, 1) orthographic"),
    ("ivec2", "u_input_size", "depth input, guard band included"),
    ("ivec2", "u_output_size", ""),
    ("int", "u_guard", "guard band in texels, each side"),
    ("float", "u_far_depth", "window depth of the far plane: 1 (standard) or 0 (reversed Z)"),
    ("float", "u_radius", "falloff radius, view-space units"),
    ("float", "u_depth_tolerance", "relative view-depth difference treated as another surface"),
    ("float", "u_strength", "the output's exponent: V -> V^strength (1: unchanged)"),
], "core/frame_block.glsl")

# The line layout of the LSAO pass (lsao_gl.layout).
LINES = UniformBlock("Lines", UNIFORM_BLOCKS["LINES"], [
    ("int", "u_orientation_count", ""),
    ("int", "u_sample_spacing", ""),
    ("int", "u_set_size", "orientations per direction set"),
    ("int", "u_total_lines", "lines of all orientations"),
    ("int", "u_segment_length", "samples per sweep invocation (lsao_gl.segments)"),
    ("int", "u_segment_count", "sweep invocations: segments of all lines"),
    ("float", "u_thickness", "slab thickness prior: view units, or a fraction of the distance to the eye"),
    ("ivec2", "u_record_rows", "output rows whose records the records buffer holds: (first, count)"),
    ("ivec2", "u_gather_rows", "output rows the gather fills in this dispatch: [first, end)"),
], "core/lines_block.glsl")


def generated_includes() -> dict:
    """include name -> generated GLSL text, served by the ShaderLibrary."""
    return {block.include: block.glsl() for block in (FRAME, LINES)}
