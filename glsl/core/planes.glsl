// Reduced resolution: a reduced texel's tangent plane as the upsample reads it, one 8-byte texel
// (rg32ui): the plane's offset w as a float (the plane test needs its full precision: 1 % of the
// view distance is the tolerance) and its unit normal in octahedral coordinates, 16 bits per
// axis (a step of 3e-5). The offset is that of the stored normal through the texel's point, so
// the stored plane passes through it. Without normals the plane is z = -w and the normal word 0;
// sky is the plane w = SKY_Z, which no point lies near.
// Written by downsample.comp, read by upsample.comp; lsao_gl.testing.reduced_twin decodes the same.

const float PLANE_NORMAL_MAX = 32767.0;    // a code c in -32767..32767 is stored as c + 32767

vec2 sign_not_zero(vec2 v) { return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0); }

uint encode_normal(vec3 n) {
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if (n.z < 0.0) p = (1.0 - abs(p.yx)) * sign_not_zero(p);
    uvec2 c = uvec2(round(clamp(p, -1.0, 1.0) * PLANE_NORMAL_MAX) + PLANE_NORMAL_MAX);
    return c.x | (c.y << 16);
}

vec3 decode_normal(uint bits) {
    vec2 p = (vec2(uvec2(bits, bits >> 16) & 0xFFFFu) - PLANE_NORMAL_MAX) / PLANE_NORMAL_MAX;
    vec3 n = vec3(p, 1.0 - abs(p.x) - abs(p.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * sign_not_zero(n.xy);
    return normalize(n);
}
