// Unit normals in octahedral coordinates (two numbers in [-1, 1]): the reconstruction's packed
// (z, V, normal) texel keeps them as floats, the upsample's planes quantize them (planes.glsl).

const vec2 NO_OCTAHEDRAL = vec2(2.0, 0.0);    // outside [-1, 1]: no normal

vec2 sign_not_zero(vec2 v) { return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0); }

// n: nonzero (unit or not).
vec2 octahedral(vec3 n) {
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z < 0.0 ? (1.0 - abs(p.yx)) * sign_not_zero(p) : p;
}

vec3 from_octahedral(vec2 p) {
    vec3 n = vec3(p, 1.0 - abs(p.x) - abs(p.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * sign_not_zero(n.xy);
    return normalize(n);
}
