// Reduced resolution, out: each output pixel takes V from the 4 x 4 reduced texels around it,
// weighted by a tent two reduced texels wide on either side times surface agreement, so that V
// crosses neither a depth discontinuity nor a crease: a tap counts only where the pixel lies on
// the tap's tangent plane (within MERGE_PLANE_TOLERANCE of the pixel's view distance) and faces
// the same way (the reconstruction's normal ramp); without normals, where its depth agrees
// within the same tolerance. The tent is wider than a bilinear one so that a scene moving by a
// pixel does not flicker at the reduced grid's period (docs/stability.md at half resolution:
// bilinear taps flickered 1.3x as much as this tent, one 1.5 texels wide 1.1x), and so that a
// pixel beside a silhouette finds taps of its own surface beyond the blocks that kept the near
// one (with 2 x 2 taps at a quarter resolution, floor pixels beside a box took the box's V).
//
// One invocation per block of BLOCK_X x BLOCK_Y cells of the reduced grid (a cell lies between
// four reduced texel centres; its REDUCTION x REDUCTION output pixels have the same 4 x 4 taps):
// the block's (3 + BLOCK_X) x (3 + BLOCK_Y) taps are loaded (a plane of core/planes.glsl and a
// V: 12 bytes) and decoded once for all its pixels: 2 x 1 cells load 20 taps for 8 pixels at
// half resolution where one cell per invocation loaded 32.
//
// NORMALS    0 none, 1 the app's normal texture, 2 the buffer of normals from depth
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"

#include "core/normals.glsl"
#include "core/planes.glsl"
// Per reduced input texel its tangent plane (downsample.comp); sky: a plane no point lies near.
layout(rg32ui, binding = IMAGE_AUX2) uniform readonly uimage2D u_low_planes;
layout(r32f, binding = IMAGE_AUX) uniform readonly image2D u_low_visibility;
layout(r32f, binding = IMAGE_OUTPUT) uniform writeonly image2D u_visibility;
uniform ivec2 u_low_output_size;
uniform int u_low_guard;     // the reduced output's first texel: guard band / REDUCTION, rounded down
uniform ivec2 u_cells;       // cells holding output pixels
uniform ivec2 u_first_cell;  // the first one's lower left reduced texel, in reduced input texels

const int TAP_SIDE = 2 * UPSAMPLE_REACH;
const ivec2 WINDOW = TAP_SIDE + ivec2(BLOCK_X, BLOCK_Y) - 1;     // the block's taps per axis

// 1 on the pixel's surface, falling to 0 off it (the reconstruction's plane and normal ramps);
// m: the pixel's distance from the tap's tangent plane in units of the tolerance, and 1 - the
// cosine between their normals.
float agreement(vec2 m) {
    return max(0.0, 1.0 - m.x) * smoothstep(MERGE_NORMAL_LO, MERGE_NORMAL_HI, 1.0 - m.y);
}

// The tap loads of the block, shared by its pixels.
vec4 planes[WINDOW.x * WINDOW.y];     // (normal, offset); without normals the plane z = -offset
float vs[WINDOW.x * WINDOW.y];

// Tap i (of the 4 x 4 of cell c of the block)'s (weight x V, weight) for the pixel at p (unit
// normal n; 1 / its plane tolerance `inv_tolerance`) at `f` in the cell. i, c and f are
// literals at every call (the macros below), so that the tent's weights and the tap's place in
// the block fold into constants: about a quarter of a tap's arithmetic (the stage 0.88x its
// CPU time on llvmpipe against a loop, the output the same).
vec2 tap(const int i, const ivec2 c, const vec2 f, vec3 p, vec3 n, float inv_tolerance) {
    int j = (c.y + i / TAP_SIDE) * WINDOW.x + c.x + i % TAP_SIDE;
#if NORMALS
    vec2 m = vec2(abs(dot(planes[j].xyz, p) + planes[j].w) * inv_tolerance, 1.0 - dot(planes[j].xyz, n));
#else
    vec2 m = vec2(abs(p.z + planes[j].w) * inv_tolerance, 0.0);
#endif
    vec2 d = vec2(i % TAP_SIDE, i / TAP_SIDE) - float(UPSAMPLE_REACH - 1);
    vec2 tent = max(vec2(0.0), 1.0 - abs(d - f) / float(UPSAMPLE_REACH));
    float w = tent.x * tent.y * (agreement(m) + UPSAMPLE_FALLBACK / (1.0 + m.x + m.y / (1.0 - MERGE_NORMAL_HI)));
    return vec2(w * vs[j], w);
}

#if UPSAMPLE_REACH != 2
#error "SUM_TAPS lists 4 x 4 taps (UPSAMPLE_REACH 2)"
#endif
#define SUM_TAPS(c, f, p, n, t) (tap(0, c, f, p, n, t) + tap(1, c, f, p, n, t) + tap(2, c, f, p, n, t) \
    + tap(3, c, f, p, n, t) + tap(4, c, f, p, n, t) + tap(5, c, f, p, n, t) + tap(6, c, f, p, n, t) \
    + tap(7, c, f, p, n, t) + tap(8, c, f, p, n, t) + tap(9, c, f, p, n, t) + tap(10, c, f, p, n, t) \
    + tap(11, c, f, p, n, t) + tap(12, c, f, p, n, t) + tap(13, c, f, p, n, t) + tap(14, c, f, p, n, t) \
    + tap(15, c, f, p, n, t))

// Output pixel k of cell c of the block (k and c literals: see tap), `first` the block's first
// pixel: V from the cell's taps, on its surface.
void upsample_pixel(ivec2 first, const ivec2 c, const int k) {
    ivec2 texel = first + REDUCTION * c + ivec2(k % REDUCTION, k / REDUCTION);
    ivec2 pixel = texel - u_guard;
    if (any(lessThan(pixel, ivec2(0))) || any(greaterThanEqual(pixel, u_output_size))) return;
    float z = fetch_z(texel);
    if (is_sky(z)) {
        imageStore(u_visibility, pixel, vec4(1.0));
        return;
    }
    vec3 p = view_position_at(texel, z);
    vec3 n = unit_normal(texel);
    float inv_tolerance = 1.0 / (MERGE_PLANE_TOLERANCE * length(p));
    // the pixel's centre from the cell's lower left texel, in reduced texels: within [0, 1)
    vec2 f = (vec2(k % REDUCTION, k / REDUCTION) + 0.5) / float(REDUCTION);
    // A pixel that no tap agrees with (the far side of a silhouette whose blocks kept the
    // near surface, a face narrower than a block) takes the least mismatched of them: the
    // FALLBACK term, far below any agreeing tap's weight, decides only then.
    vec2 acc = SUM_TAPS(c, f, p, n, inv_tolerance);       // (sum of w V, sum of w)
    // 0: every tap sky, or past the fallback's range
    imageStore(u_visibility, pixel, vec4(acc.y > 0.0 ? acc.x / acc.y : 1.0));
}

#if REDUCTION == 2
#define UPSAMPLE_CELL(first, c) upsample_pixel(first, c, 0); upsample_pixel(first, c, 1); \
    upsample_pixel(first, c, 2); upsample_pixel(first, c, 3)
#elif REDUCTION == 4
#define UPSAMPLE_ROW(first, c, r) upsample_pixel(first, c, 4 * r); upsample_pixel(first, c, 4 * r + 1); \
    upsample_pixel(first, c, 4 * r + 2); upsample_pixel(first, c, 4 * r + 3)
#define UPSAMPLE_CELL(first, c) UPSAMPLE_ROW(first, c, 0); UPSAMPLE_ROW(first, c, 1); \
    UPSAMPLE_ROW(first, c, 2); UPSAMPLE_ROW(first, c, 3)
#else
#error "UPSAMPLE_CELL lists the pixels of a cell for REDUCTION 2 and 4"
#endif

void main() {
    ivec2 cell = ivec2(gl_GlobalInvocationID.xy) * ivec2(BLOCK_X, BLOCK_Y);     // the block's first
    if (any(greaterThanEqual(cell, u_cells))) return;
    // the block's lower left reduced texel; taps past the reduced output repeat its edge (sky
    // taps weigh 0 through their plane)
    ivec2 base = u_first_cell + cell;
    for (int i = 0; i < WINDOW.x * WINDOW.y; ++i) {
        ivec2 at = base + ivec2(i % WINDOW.x, i / WINDOW.x) - (UPSAMPLE_REACH - 1) - u_low_guard;
        at = clamp(at, ivec2(0), u_low_output_size - 1);      // in the reduced output
        uvec2 plane = imageLoad(u_low_planes, at + u_low_guard).xy;
#if NORMALS
        planes[i] = vec4(decode_normal(plane.y), uintBitsToFloat(plane.x));
#else
        planes[i] = vec4(0.0, 0.0, 1.0, uintBitsToFloat(plane.x));
#endif
        vs[i] = imageLoad(u_low_visibility, at).r;
    }
    // the cells' pixels: input texels t with floor((t + 1/2) / REDUCTION - 1/2) = base + c
    ivec2 first = base * REDUCTION + REDUCTION / 2;
    UPSAMPLE_CELL(first, ivec2(0, 0));
    bvec2 more = lessThan(cell + 1, u_cells);      // a block past the grid's last cell
#if BLOCK_X == 2
    if (more.x) { UPSAMPLE_CELL(first, ivec2(1, 0)); }
#endif
#if BLOCK_Y == 2
    if (more.y) { UPSAMPLE_CELL(first, ivec2(0, 1)); }
#endif
#if BLOCK_X == 2 && BLOCK_Y == 2
    if (all(more)) { UPSAMPLE_CELL(first, ivec2(1, 1)); }
#endif
#if BLOCK_X > 2 || BLOCK_Y > 2
#error "blocks of 1 or 2 cells per axis"
#endif
}
