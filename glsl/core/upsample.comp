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
// V: 12 bytes) and decoded once for all its pixels: 2 x 2 cells load 25 taps for 16 pixels at
// half resolution where one cell per invocation loaded 64.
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

// The block's output pixels, q = 0 .. PIXELS - 1: cell q / REDUCTION^2 of the block (row by
// row), pixel q % REDUCTION^2 of the cell (row by row). Each pixel's state (view position, unit
// normal, 1 / plane tolerance, running sums) is set up once; then every tap adds into every
// pixel in turn, so that a tap's plane is loaded once for all of them and only the pixels'
// state stays live across the taps (the stage 0.93x its CPU time on llvmpipe at half resolution
// and 0.81x to 0.84x at a quarter against each pixel summing its 16 taps in turn: fewer live
// values; the same sums in the same order, within 8e-7 as the compiler contracts them).
const int CELL_PIXELS = REDUCTION * REDUCTION;
const int PIXELS = CELL_PIXELS * BLOCK_X * BLOCK_Y;
vec3 ps[PIXELS];
vec3 ns[PIXELS];
float inv_tolerances[PIXELS];
vec2 sums[PIXELS];           // (sum of w V, sum of w)
bool inside[PIXELS];         // in the output
bool surface[PIXELS];        // in the output and not sky

ivec2 cell_of(const int q) { return ivec2((q / CELL_PIXELS) % BLOCK_X, (q / CELL_PIXELS) / BLOCK_X); }
ivec2 texel_of_pixel(ivec2 first, const int q) {
    const int k = q % CELL_PIXELS;
    return first + REDUCTION * cell_of(q) + ivec2(k % REDUCTION, k / REDUCTION);
}
// the pixel's centre from its cell's lower left texel, in reduced texels: within [0, 1)
#define CENTRE(q) ((vec2((q % CELL_PIXELS) % REDUCTION, (q % CELL_PIXELS) / REDUCTION) + 0.5) / float(REDUCTION))

// Whether output pixel q of the block from `cell` (its first cell) is in the output: its cell
// in the grid (a block may reach past the grid's last cell), the pixel in the output's rectangle.
bool in_output(ivec2 first, ivec2 cell, const int q) {
    ivec2 pixel = texel_of_pixel(first, q) - u_guard;
    return all(lessThan(cell + cell_of(q), u_cells)) && all(greaterThanEqual(pixel, ivec2(0)))
        && all(lessThan(pixel, u_output_size));
}

// Output pixel q's state.
void set_up(ivec2 first, ivec2 cell, const int q) {
    ivec2 texel = texel_of_pixel(first, q);
    inside[q] = in_output(first, cell, q);
    ivec2 at = clamp(texel, ivec2(0), u_input_size - 1);
    float z = fetch_z(at);
    surface[q] = inside[q] && !is_sky(z);
    ps[q] = view_position_at(texel, z);
    ns[q] = unit_normal(at);
    inv_tolerances[q] = 1.0 / (MERGE_PLANE_TOLERANCE * length(ps[q]));
    sums[q] = vec2(0.0);
}

// A pixel that no tap agrees with (the far side of a silhouette whose blocks kept the near
// surface, a face narrower than a block) takes the least mismatched of them: the FALLBACK term,
// far below any agreeing tap's weight, decides only then. Sky pixels, and those past the
// fallback's range (every tap sky), get 1.
void store_pixel(ivec2 first, const int q) {
    if (!inside[q]) return;
    vec2 acc = sums[q];
    imageStore(u_visibility, texel_of_pixel(first, q) - u_guard, vec4(surface[q] && acc.y > 0.0 ? acc.x / acc.y : 1.0));
}

#define ADD_TAP(i, q) sums[q] += tap(i, cell_of(q), CENTRE(q), ps[q], ns[q], inv_tolerances[q])
#if REDUCTION * REDUCTION * BLOCK_X * BLOCK_Y == 8
#define FOR_PIXELS(M, a) M(a, 0); M(a, 1); M(a, 2); M(a, 3); M(a, 4); M(a, 5); M(a, 6); M(a, 7)
#elif REDUCTION * REDUCTION * BLOCK_X * BLOCK_Y == 16
#define FOR_PIXELS(M, a) M(a, 0); M(a, 1); M(a, 2); M(a, 3); M(a, 4); M(a, 5); M(a, 6); M(a, 7); \
    M(a, 8); M(a, 9); M(a, 10); M(a, 11); M(a, 12); M(a, 13); M(a, 14); M(a, 15)
#else
#error "FOR_PIXELS lists blocks of 8 or 16 output pixels (UPSAMPLE_BLOCKS)"
#endif
#define SET_UP(first, q) set_up(first, cell, q)
#define STORE(first, q) store_pixel(first, q)
#if UPSAMPLE_REACH != 2
#error "the taps below are 4 x 4 (UPSAMPLE_REACH 2)"
#endif
#define ADD_TAPS FOR_PIXELS(ADD_TAP, 0); FOR_PIXELS(ADD_TAP, 1); FOR_PIXELS(ADD_TAP, 2); FOR_PIXELS(ADD_TAP, 3); \
    FOR_PIXELS(ADD_TAP, 4); FOR_PIXELS(ADD_TAP, 5); FOR_PIXELS(ADD_TAP, 6); FOR_PIXELS(ADD_TAP, 7); \
    FOR_PIXELS(ADD_TAP, 8); FOR_PIXELS(ADD_TAP, 9); FOR_PIXELS(ADD_TAP, 10); FOR_PIXELS(ADD_TAP, 11); \
    FOR_PIXELS(ADD_TAP, 12); FOR_PIXELS(ADD_TAP, 13); FOR_PIXELS(ADD_TAP, 14); FOR_PIXELS(ADD_TAP, 15)
#if BLOCK_X > 2 || BLOCK_Y > 2
#error "blocks of 1 or 2 cells per axis"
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
    FOR_PIXELS(SET_UP, first);
    ADD_TAPS;
    FOR_PIXELS(STORE, first);
}
