// Pass 4 (reconstruct, with interleaved direction sets): each pixel of an n x n block was swept
// with the K directions rotated by its own fraction of 2 pi / K; merging a block gives n^2 K
// directions. A tent one block wide (MERGE_KERNEL per axis: 1 inside, 1/2 at both ends) gives
// every set the same total weight wherever it is centred, so the block's angular harmonics below
// n^2 K cancel. A neighbour on another surface gets no weight: off the centre's tangent plane
// (depth) or facing elsewhere (normals; depth alone when the estimator has none), so
// obscurance neither crosses a depth discontinuity nor a crease.
//
// NORMALS    0 none (depth only), 1 the app's normal texture, 2 reconstructed from depth
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/lines.glsl"

#include "core/octahedral.glsl"

// (z, V, octahedral normal) per pixel from the gather: its view z (sky: SKY_Z), its own set's V
// and its unit normal (NO_OCTAHEDRAL where it has none: then 0).
layout(rgba32f, binding = IMAGE_AUX) uniform readonly image2D u_unmerged;
layout(r32f, binding = IMAGE_OUTPUT) uniform writeonly image2D u_visibility;
#if BENT_NORMALS
// The bent normals merge with V's weights (xyz: view-space unit bent normal, w: V).
layout(std430, binding = BINDING_BENT_NORMALS) readonly buffer UnmergedBent { vec4 unmerged_bent[]; };
layout(rgba16f, binding = IMAGE_BENT_NORMALS) uniform writeonly image2D u_bent_normals;
vec3 bent_at(ivec2 pixel) { return unmerged_bent[pixel.y * u_output_size.x + pixel.x].xyz; }
#endif

vec3 normal_of(vec4 entry) {
#if NORMALS
    return entry.z > 1.5 ? vec3(0.0) : from_octahedral(entry.zw);
#else
    return vec3(0.0);
#endif
}

// The pixel being merged, and the merge's running sums over its neighbours.
ivec2 pixel;
vec3 p, n;             // its view position and unit normal (0: none)
float tolerance;       // its plane tolerance
vec2 merged;           // (sum, weight) over neighbours on the same surface
vec2 continuous;       // ... over neighbours the depth continues to
float beside;          // the same-surface weight of the 8 adjacent pixels
#if BENT_NORMALS
vec3 bent_merged, bent_continuous;
#endif

// Neighbour (dx, dy) into the sums. dx and dy are literals at every call (MERGE_NEIGHBOURS), so
// that its kernel weight and offset fold into constants (the stage 0.7x to 0.93x its CPU time on
// llvmpipe against a loop over the window, the output the same).
void add_neighbour(const int dx, const int dy) {
    const float kernel[] = MERGE_KERNEL;
    const int reach = kernel.length() / 2;
    ivec2 q = pixel + ivec2(dx, dy);
    if ((dx == 0 && dy == 0) || any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, u_output_size))) return;
    vec4 entry = imageLoad(u_unmerged, q);
    float qz = entry.x;
    if (is_sky(qz)) return;
    vec3 d = view_position_at(q + u_guard, qz) - p;
    float w = kernel[dx + reach] * kernel[dy + reach];
    float v = entry.y;
    bool adjacent = max(abs(dx), abs(dy)) == 1;
#if NORMALS == 0
    w *= max(0.0, 1.0 - abs(d.z) / tolerance);
    merged += w * vec2(v, 1.0);
#else
    w *= max(0.0, 1.0 - abs(dot(d, n)) / tolerance);
    continuous += w * vec2(v, 1.0);
#if BENT_NORMALS
    vec3 b = bent_at(q);
    bent_continuous += w * b;
#endif
#endif
#if NORMALS != 0
    w *= smoothstep(MERGE_NORMAL_LO, MERGE_NORMAL_HI, dot(normal_of(entry), n));
    merged += w * vec2(v, 1.0);
    beside += adjacent ? w : 0.0;
#if BENT_NORMALS
    bent_merged += w * b;
#endif
#endif
}

// Every neighbour of the window, row by row (the order of the sums).
#if INTERLEAVE == 2
#define MERGE_ROW(dy) add_neighbour(-1, dy); add_neighbour(0, dy); add_neighbour(1, dy)
#define MERGE_NEIGHBOURS MERGE_ROW(-1); MERGE_ROW(0); MERGE_ROW(1)
#elif INTERLEAVE == 4
#define MERGE_ROW(dy) add_neighbour(-2, dy); add_neighbour(-1, dy); add_neighbour(0, dy); add_neighbour(1, dy); \
    add_neighbour(2, dy)
#define MERGE_NEIGHBOURS MERGE_ROW(-2); MERGE_ROW(-1); MERGE_ROW(0); MERGE_ROW(1); MERGE_ROW(2)
#else
#error "MERGE_NEIGHBOURS lists the windows of INTERLEAVE 2 and 4"
#endif

void main() {
    pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, u_output_size))) return;
    ivec2 texel = pixel + u_guard;
    vec4 own_entry = imageLoad(u_unmerged, pixel);
    float z = own_entry.x;      // the gather's fetch_z(texel)
    if (is_sky(z)) {
        imageStore(u_visibility, pixel, vec4(1.0));
#if BENT_NORMALS
        imageStore(u_bent_normals, pixel, vec4(0.0, 0.0, 1.0, 1.0));
#endif
        return;
    }
    p = view_position_at(texel, z);
    n = normal_of(own_entry);
    tolerance = MERGE_PLANE_TOLERANCE * length(p);
    merged = vec2(own_entry.y, 1.0);
    continuous = merged;
    beside = 0.0;
#if BENT_NORMALS
    bent_merged = bent_at(pixel);
    bent_continuous = bent_merged;
#endif
    MERGE_NEIGHBOURS;
    float v = merged.x / merged.y;
#if NORMALS != 0
    // A pixel whose surface no neighbour shares (a face one pixel wide, seen edge-on) would
    // keep its one set's angular noise: it takes the sets of the neighbours its depth continues,
    // blended in as its adjacent same-surface neighbours' weight falls below MERGE_ALONE.
    float joined = clamp(beside / MERGE_ALONE, 0.0, 1.0);
    v = mix(continuous.x / continuous.y, v, joined);
#endif
    imageStore(u_visibility, pixel, vec4(v));
#if BENT_NORMALS && NORMALS != 0
    vec3 bent = mix(bent_continuous / continuous.y, bent_merged / merged.y, joined);
    float bl = length(bent);
    imageStore(u_bent_normals, pixel, vec4(bl > 0.0 ? bent / bl : bent_at(pixel), v));
#endif
}
