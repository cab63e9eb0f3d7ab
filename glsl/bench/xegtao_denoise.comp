// XeGTAO pass 3 (its default: one "sharp" pass): each pixel averages its 3x3 neighbourhood,
// the four direct neighbours weighted by the edges both pixels agree on, the diagonals by the
// edges along the two paths to them, the centre by a fixed beta; a pixel walled in on 3 or 4
// sides leaks a little of its neighbours in (less aliasing). As shipped, one invocation takes
// two horizontal neighbours and gathers their 4 x 3 neighbourhood: three gathers of edges and
// four of AO terms where each pixel alone fetched 14 texels.
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"
#include "bench/xegtao.glsl"

layout(binding = UNIT_AUX) uniform sampler2D u_ao_term;
layout(binding = UNIT_AUX2) uniform sampler2D u_edges;
layout(r32f, binding = IMAGE_OUTPUT) uniform writeonly image2D u_visibility;

vec4 decode_edges(float value) {
    uint bits = uint(value * 255.5);
    return vec4(uvec4(bits >> 6u, bits >> 4u, bits >> 2u, bits) & 3u) / 3.0;   // L R T B
}

// One pixel from its packed edges (centre, left, right, top, bottom: top is +y, GL's row order)
// and its 3 x 3 AO terms t[row][column], row 0 the bottom.
float denoise(float centre, float left, float right, float top, float bottom, vec3 t[3]) {
    vec4 el = decode_edges(left), er = decode_edges(right), et = decode_edges(top), eb = decode_edges(bottom);
    vec4 ec = decode_edges(centre) * vec4(el.y, er.x, et.w, eb.z);      // both sides must agree
    const float LEAK_THRESHOLD = 2.5, LEAK_STRENGTH = 0.5;
    float edginess = clamp(4.0 - LEAK_THRESHOLD - dot(ec, vec4(1.0)), 0.0, 1.0) / (4.0 - LEAK_THRESHOLD) * LEAK_STRENGTH;
    ec = clamp(ec + edginess, 0.0, 1.0);
    const float DIAGONAL = 0.85 * 0.5;
    float w_tl = DIAGONAL * (ec.x * el.z + ec.z * et.x);
    float w_tr = DIAGONAL * (ec.z * et.y + ec.y * er.z);
    float w_bl = DIAGONAL * (ec.w * eb.x + ec.x * el.w);
    float w_br = DIAGONAL * (ec.y * er.w + ec.w * eb.y);
    float sum = XE_DENOISE_BETA * t[1].y;
    float weight = XE_DENOISE_BETA;
    sum += ec.x * t[1].x + ec.y * t[1].z + ec.z * t[2].y + ec.w * t[0].y;
    sum += w_tl * t[2].x + w_tr * t[2].z + w_bl * t[0].x + w_br * t[0].z;
    weight += dot(ec, vec4(1.0)) + w_tl + w_tr + w_bl + w_br;
    return xe_unorm8(sum / weight * XE_TERM_SCALE);
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy) * ivec2(2, 1);     // and its right neighbour
    if (any(greaterThanEqual(pixel, u_output_size))) return;
    // A gather at the corner below left of `pixel` returns texels (-1, 0), (0, 0), (0, -1), (-1, -1)
    // relative to it (x, y, z, w; the sampler clamps at the edges, as the per-pixel fetches did).
    vec2 corner = vec2(pixel) / vec2(u_output_size);
    vec4 e0 = textureGatherOffset(u_edges, corner, ivec2(0, 0));      // (-1, 0) (0, 0) (0, -1) (-1, -1)
    vec4 e1 = textureGatherOffset(u_edges, corner, ivec2(2, 0));      // (1, 0) (2, 0) (2, -1) (1, -1)
    vec4 e2 = textureGatherOffset(u_edges, corner, ivec2(1, 2));      // (0, 2) (1, 2) (1, 1) (0, 1)
    vec4 a0 = textureGatherOffset(u_ao_term, corner, ivec2(0, 0));    // (-1, 0) (0, 0) (0, -1) (-1, -1)
    vec4 a1 = textureGatherOffset(u_ao_term, corner, ivec2(2, 0));    // (1, 0) (2, 0) (2, -1) (1, -1)
    vec4 a2 = textureGatherOffset(u_ao_term, corner, ivec2(0, 2));    // (-1, 2) (0, 2) (0, 1) (-1, 1)
    vec4 a3 = textureGatherOffset(u_ao_term, corner, ivec2(2, 2));    // (1, 2) (2, 2) (2, 1) (1, 1)
    // rows y - 1, y, y + 1 of columns x - 1 .. x + 2
    vec4 below = vec4(a0.w, a0.z, a1.w, a1.z), row = vec4(a0.x, a0.y, a1.x, a1.y), above = vec4(a2.w, a2.z, a3.w, a3.z);
    vec3 left_terms[3] = vec3[3](below.xyz, row.xyz, above.xyz);
    imageStore(u_visibility, pixel, vec4(denoise(e0.y, e0.x, e1.x, e2.w, e0.z, left_terms)));
    if (pixel.x + 1 < u_output_size.x) {
        vec3 right_terms[3] = vec3[3](below.yzw, row.yzw, above.yzw);
        imageStore(u_visibility, pixel + ivec2(1, 0), vec4(denoise(e1.x, e0.y, e1.y, e2.z, e1.w, right_terms)));
    }
}
