// Pass 5 (the last, only when asked): the strength, then what an ambient term needs besides V,
// from V and the bent normal. One 8x8 tile per workgroup. The strength (V -> V^u_strength) is
// applied here because every setting's V is final by now (the gather's without interleaving,
// the reconstruction's with it), so bent normals' w and the lighting outputs below all see the
// same V; at 1 the host skips a stage that would only copy.
//
// MULTI_BOUNCE        the GTAO paper's cubic fit of multi-bounce visibility from V and the
//                     app's albedo (Jimenez et al. 2016, fitted to ray-traced interreflections)
// SPECULAR_OCCLUSION  the share of the specular cone (about the reflected view vector, its
//                     angle from the roughness) inside the visibility cone (about the bent
//                     normal, cos = sqrt(1 - V): the cone with V's cosine-weighted measure);
//                     the cap intersection is the smooth approximation of Oat and Sander 2007
// ROUGHNESS_TEXTURE   1: roughness per texel (red channel), 0: the uniform u_roughness
// NORMALS             1 the app's normal texture, 2 reconstructed from depth (normals.comp)
// BENT_NORMALS        1: the bent-normal output exists (its w is V)
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"

layout(r32f, binding = IMAGE_OUTPUT) uniform image2D u_visibility;
#if BENT_NORMALS
layout(rgba16f, binding = IMAGE_BENT_NORMALS) uniform image2D u_bent_normals;
#endif
#if MULTI_BOUNCE
layout(binding = UNIT_ALBEDO) uniform sampler2D u_albedo;
layout(rgba16f, binding = IMAGE_MULTI_BOUNCE) uniform writeonly image2D u_multi_bounce;
#endif
#if SPECULAR_OCCLUSION
layout(r16f, binding = IMAGE_SPECULAR) uniform writeonly image2D u_specular;
#if ROUGHNESS_TEXTURE
layout(binding = UNIT_ROUGHNESS) uniform sampler2D u_roughness_map;
#else
uniform float u_roughness;
#endif
#if NORMALS == 1
layout(binding = UNIT_INPUT) uniform sampler2D u_normals;
uniform int u_normals_unorm;
#else
layout(std430, binding = BINDING_NORMALS) readonly buffer Normals { vec4 normals[]; };
#endif
#endif

const float PI = 3.14159265358979;

vec3 multi_bounce(float v, vec3 albedo) {
    vec3 a = 2.0404 * albedo - 0.3324;
    vec3 b = -4.7951 * albedo + 0.6417;
    vec3 c = 2.7552 * albedo + 0.6903;
    return max(vec3(v), ((v * a + b) * v + c) * v);
}

// Solid angle of the intersection of two caps (half-angles r1, r2, axes d apart), smoothly
// between "disjoint" and "one inside the other".
float cap_area(float r) { float h = sin(0.5 * r); return 4.0 * PI * h * h; }   // 2 pi (1 - cos r)

float cap_intersection(float r1, float r2, float d) {
    float full = cap_area(min(r1, r2));
    float lo = abs(r1 - r2), hi = r1 + r2;
    if (d <= lo) return full;
    if (d >= hi) return 0.0;
    return full * smoothstep(0.0, 1.0, 1.0 - (d - lo) / (hi - lo));
}

float specular_occlusion(float v, vec3 bent, vec3 n, vec3 e, float roughness) {
    float alpha = max(roughness * roughness, 1.0e-3);             // GGX alpha
    float phong = max(2.0 / (alpha * alpha) - 2.0, 0.0);          // its Phong exponent
    float spec = acos(pow(0.25, 1.0 / (phong + 1.0)));            // the cone with ~3/4 of the lobe
    float vis = acos(sqrt(clamp(1.0 - v, 0.0, 1.0)));
    vec3 r = reflect(-e, n);
    float d = acos(clamp(dot(bent, r), -1.0, 1.0));
    return clamp(cap_intersection(vis, spec, d) / max(cap_area(spec), 1.0e-12), 0.0, 1.0);
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, u_output_size))) return;
    ivec2 texel = pixel + u_guard;
    float v = imageLoad(u_visibility, pixel).r;
    if (u_strength != 1.0) {
        v = pow(v, u_strength);
        imageStore(u_visibility, pixel, vec4(v));
#if BENT_NORMALS
        imageStore(u_bent_normals, pixel, vec4(imageLoad(u_bent_normals, pixel).xyz, v));
#endif
    }
#if MULTI_BOUNCE
    vec3 albedo = clamp(texelFetch(u_albedo, texel, 0).rgb, 0.0, 1.0);
    imageStore(u_multi_bounce, pixel, vec4(multi_bounce(v, albedo), v));
#endif
#if SPECULAR_OCCLUSION
    float z = fetch_z(texel);
    if (is_sky(z)) { imageStore(u_specular, pixel, vec4(1.0)); return; }
    vec3 e = toward_eye(view_position_at(texel, z));
#if NORMALS == 1
    vec3 n = texelFetch(u_normals, texel, 0).xyz;
    if (u_normals_unorm == 1) n = n * 2.0 - 1.0;
#else
    vec3 n = normals[texel.y * u_input_size.x + texel.x].xyz;
#endif
    float nl = length(n);
    n = nl > 0.0 ? n / nl : e;
#if ROUGHNESS_TEXTURE
    float roughness = clamp(texelFetch(u_roughness_map, texel, 0).r, 0.0, 1.0);
#else
    float roughness = u_roughness;
#endif
    vec3 bent = normalize(imageLoad(u_bent_normals, pixel).xyz);
    imageStore(u_specular, pixel, vec4(specular_occlusion(v, bent, n, e, roughness)));
#endif
}
