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
#include "core/merge.glsl"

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

// One invocation per block of BLOCK_X x BLOCK_Y pixels: the window of texels their kernels
// cover is loaded and decoded (view position, unit normal) once for all of them, 16 texels for
// 4 pixels with 2 x 2 blocks at interleave 2 where each pixel alone loaded 9.
const float kernel[] = MERGE_KERNEL;
const int reach = kernel.length() / 2;
const ivec2 WINDOW = ivec2(BLOCK_X, BLOCK_Y) + 2 * reach;
const int WINDOW_TEXELS = WINDOW.x * WINDOW.y;
bool surface[WINDOW_TEXELS];     // in the output and not sky
vec3 positions[WINDOW_TEXELS];   // view space
vec3 normals[WINDOW_TEXELS];     // unit (0: none)
float values[WINDOW_TEXELS];     // the texel's own set's V
#if BENT_NORMALS
vec3 bents[WINDOW_TEXELS];
#endif

// The pixel being merged, and the merge's running sums over its neighbours.
vec3 p, n;             // its view position and unit normal (0: none)
float tolerance;       // its plane tolerance
vec2 merged;           // (sum, weight) over neighbours on the same surface
vec2 continuous;       // ... over neighbours the depth continues to
float beside;          // the same-surface weight of the 8 adjacent pixels
#if BENT_NORMALS
vec3 bent_merged, bent_continuous;
#endif

// Neighbour (dx, dy) of the block's pixel c into the sums. c, dx and dy are literals at every
// call (MERGE_PIXEL), so that its kernel weight and window index fold into constants (the
// stage 0.7x to 0.93x its CPU time on llvmpipe against a loop over the window, the output the
// same).
void add_neighbour(const ivec2 c, const int dx, const int dy) {
    const int j = (c.y + dy + reach) * WINDOW.x + c.x + dx + reach;
    if ((dx == 0 && dy == 0) || !surface[j]) return;
    vec3 d = positions[j] - p;
    float w = kernel[dx + reach] * kernel[dy + reach];
    float v = values[j];
    bool adjacent = max(abs(dx), abs(dy)) == 1;
    w *= plane_agreement(d, n, tolerance);
#if NORMALS != 0
    continuous += w * vec2(v, 1.0);
#if BENT_NORMALS
    bent_continuous += w * bents[j];
#endif
    w *= normal_agreement(normals[j], n);
    beside += adjacent ? w : 0.0;
#if BENT_NORMALS
    bent_merged += w * bents[j];
#endif
#endif
    merged += w * vec2(v, 1.0);
}

// Every neighbour of the window, row by row (the order of the sums).
#if INTERLEAVE == 2
#define MERGE_ROW(c, dy) add_neighbour(c, -1, dy); add_neighbour(c, 0, dy); add_neighbour(c, 1, dy)
#define MERGE_NEIGHBOURS(c) MERGE_ROW(c, -1); MERGE_ROW(c, 0); MERGE_ROW(c, 1)
#elif INTERLEAVE == 4
#define MERGE_ROW(c, dy) add_neighbour(c, -2, dy); add_neighbour(c, -1, dy); add_neighbour(c, 0, dy); \
    add_neighbour(c, 1, dy); add_neighbour(c, 2, dy)
#define MERGE_NEIGHBOURS(c) MERGE_ROW(c, -2); MERGE_ROW(c, -1); MERGE_ROW(c, 0); MERGE_ROW(c, 1); MERGE_ROW(c, 2)
#else
#error "MERGE_NEIGHBOURS lists the windows of INTERLEAVE 2 and 4"
#endif

// Pixel c of the block starting at `first` (c a literal: see add_neighbour).
void merge_pixel(ivec2 first, const ivec2 c) {
    ivec2 pixel = first + c;
    if (any(greaterThanEqual(pixel, u_output_size))) return;
    const int j = (c.y + reach) * WINDOW.x + c.x + reach;
    if (!surface[j]) {
        imageStore(u_visibility, pixel, vec4(1.0));
#if BENT_NORMALS
        imageStore(u_bent_normals, pixel, vec4(0.0, 0.0, 1.0, 1.0));
#endif
        return;
    }
    p = positions[j];
    n = normals[j];
    tolerance = MERGE_PLANE_TOLERANCE * length(p);
    merged = vec2(values[j], 1.0);
    continuous = merged;
    beside = 0.0;
#if BENT_NORMALS
    bent_merged = bents[j];
    bent_continuous = bent_merged;
#endif
    MERGE_NEIGHBOURS(c);
    float v = merged.x / merged.y;
#if NORMALS != 0
    // alone on its surface: the sets of the neighbours its depth continues to (core/merge.glsl)
    float joined = joined_share(beside);
    v = mix(continuous.x / continuous.y, v, joined);
#endif
    imageStore(u_visibility, pixel, vec4(v));
#if BENT_NORMALS && NORMALS != 0
    vec3 bent = mix(bent_continuous / continuous.y, bent_merged / merged.y, joined);
    float bl = length(bent);
    imageStore(u_bent_normals, pixel, vec4(bl > 0.0 ? bent / bl : bents[j], v));
#endif
}

// The block's pixels, row by row.
#if BLOCK_X == 1
#define MERGE_BLOCK_ROW(y) merge_pixel(first, ivec2(0, y))
#elif BLOCK_X == 2
#define MERGE_BLOCK_ROW(y) merge_pixel(first, ivec2(0, y)); merge_pixel(first, ivec2(1, y))
#else
#error "blocks of 1 or 2 pixels per axis"
#endif
#if BLOCK_Y != 1 && BLOCK_Y != 2
#error "blocks of 1 or 2 pixels per axis"
#endif

void main() {
    ivec2 first = ivec2(gl_GlobalInvocationID.xy) * ivec2(BLOCK_X, BLOCK_Y);
    if (any(greaterThanEqual(first, u_output_size))) return;
    for (int i = 0; i < WINDOW_TEXELS; ++i) {
        // branch-free, so that the loop unrolls and the window stays in registers
        ivec2 q = first + ivec2(i % WINDOW.x, i / WINDOW.x) - reach;
        bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, u_output_size));
        vec4 entry = imageLoad(u_unmerged, clamp(q, ivec2(0), u_output_size - 1));
        surface[i] = inside && !is_sky(entry.x);
        positions[i] = view_position_at(q + u_guard, entry.x);
        normals[i] = normal_of(entry);
        values[i] = entry.y;
#if BENT_NORMALS
        bents[i] = bent_at(clamp(q, ivec2(0), u_output_size - 1));
#endif
    }
    MERGE_BLOCK_ROW(0);
#if BLOCK_Y == 2
    MERGE_BLOCK_ROW(1);
#endif
}
