// Reduced resolution: a reduced texel's tangent plane as the upsample reads it, one 8-byte texel
// (rg32ui): the plane's offset w as a float (the plane test needs its full precision: 1 % of the
// view distance is the tolerance) and its unit normal in octahedral coordinates, 16 bits per
// axis (a step of 3e-5). The offset is that of the stored normal through the texel's point, so
// the stored plane passes through it. Without normals the plane is z = -w and the normal word 0;
// sky is the plane w = SKY_Z, which no point lies near.
// Written by downsample.comp, read by upsample.comp; lsao_gl.testing.reduced_twin decodes the same.

#include "core/octahedral.glsl"

const float PLANE_NORMAL_MAX = 32767.0;    // a code c in -32767..32767 is stored as c + 32767

uint encode_normal(vec3 n) {
    uvec2 c = uvec2(round(clamp(octahedral(n), -1.0, 1.0) * PLANE_NORMAL_MAX) + PLANE_NORMAL_MAX);
    return c.x | (c.y << 16);
}

vec3 decode_normal(uint bits) {
    return from_octahedral((vec2(uvec2(bits, bits >> 16) & 0xFFFFu) - PLANE_NORMAL_MAX) / PLANE_NORMAL_MAX);
}
