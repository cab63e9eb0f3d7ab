// The normals a per-pixel stage reads, by its NORMALS switch: 0 none, 1 the app's normal
// texture (bound on UNIT_INPUT; float textures hold n, 8-bit ones n * 0.5 + 0.5), 2 the
// buffer of normals reconstructed from depth (normals.comp), both per input texel.
#if NORMALS == 1
layout(binding = UNIT_INPUT) uniform sampler2D u_normals;
uniform int u_normals_unorm;   // 1: stored as n * 0.5 + 0.5
#elif NORMALS == 2
layout(std430, binding = BINDING_NORMALS) readonly buffer Normals { vec4 normals[]; };
#endif

// The unit normal at an input texel; 0 where there is none (no normals, or a zero vector).
vec3 unit_normal(ivec2 texel) {
#if NORMALS == 1
    vec3 n = texelFetch(u_normals, texel, 0).xyz;
    n = u_normals_unorm == 1 ? n * 2.0 - 1.0 : n;
    float len = length(n);
    return len > 0.0 ? n / len : vec3(0.0);
#elif NORMALS == 2
    return normals[texel.y * u_input_size.x + texel.x].xyz;
#else
    return vec3(0.0);
#endif
}
