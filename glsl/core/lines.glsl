// The line layout of the LSAO pass (must match lsao_gl/layout.py bit for bit: all integer
// arithmetic) and its per-pixel records.
#include "core/view.glsl"
#include "core/lines_block.glsl"

#ifndef INTERLEAVE
#define INTERLEAVE 1
#endif

// Direction sets (lsao_gl/layout.py): with INTERLEAVE n (a compile-time switch: the divisions
// by n become shifts) the input's texels fall into n x n
// cells, texel (x, y) in cell (x mod n, y mod n); each cell's sub-image is swept by its own set
// of orientations. An orientation sweeps lines along its major axis (x or y) of the sub-image.
// Line j, at sub-image major coordinate u, lies on minor coordinate (j*L + M*u + B) / 2^16
// before rounding; its receiver there is the sub-image texel floor((j*L + M*u + B) / 2^16).
// L = line spacing, M = slope, B = offset, all 16.16 fixed point. Between two receivers the
// line is sampled at the input's own resolution too (occluders only), so no surface detail
// between a cell's texels is lost.
struct Orientation {
    ivec4 layout_;     // (major axis 0=x 1=y, M, L, B)
    ivec4 extent;      // (line count, first global line index, unused, unused)
    vec4 direction;    // (step between receivers x, y in input texels, unused, unused)
    ivec4 cell;        // (cell x, cell y, receiver phase, slot in the direction set)
};

layout(std430, binding = BINDING_ORIENTATIONS) readonly buffer Orientations { Orientation orientations[]; };
int floor_div(int a, int b) {  // b > 0
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// The same, exact while |a / b| < 2^21 (every per-texel use: quotients are texel indices):
// a float estimate off by at most one, corrected with integer multiplies. CPUs have no vector
// integer division (llvmpipe issues one scalar divide per lane), GPUs emulate it.
int floor_div_near(int a, int b) {  // b > 0
    int q = int(floor(float(a) / float(b)));
    int r = a - q * b;
    return q + (r < 0 ? -1 : 0) + (r >= b ? 1 : 0);
}

// Sub-image size along (major, minor).
ivec2 major_minor_size(Orientation o) {
    ivec2 sub = (u_input_size - o.cell.xy + INTERLEAVE - 1) / INTERLEAVE;
    return o.layout_.x == 0 ? sub : sub.yx;
}

// The input texel of the sub-image texel at major u, minor v.
ivec2 texel_of(Orientation o, int u, int v) {
    return (o.layout_.x == 0 ? ivec2(u, v) : ivec2(v, u)) * INTERLEAVE + o.cell.xy;
}

int line_row(Orientation o, int line, int u) {
    return floor_div(line * o.layout_.z + o.layout_.y * u + o.layout_.w, FIX_ONE);
}

// Receivers sit at sub-image major coordinate u = k * sample_spacing + phase.
int receiver_u(Orientation o, int k) { return k * u_sample_spacing + o.cell.z; }

// Input-texel minor coordinate, 16.16 with the rounding half, of `line` at `step` input
// texels along the major axis from the cell's first texel (step = n * u at a receiver).
// Exact integers (|M * step| < 2^30 for inputs up to MAX_SIZE): lsao_gl/layout.py fixed_minor.
int line_position(Orientation o, int line, int step) {
    int sub = line * o.layout_.z + o.layout_.w + floor_div(o.layout_.y * step, INTERLEAVE);
    int cell_minor = o.layout_.x == 0 ? o.cell.y : o.cell.x;
    return INTERLEAVE * (sub - FIX_ONE / 2) + cell_minor * FIX_ONE + FIX_ONE / 2;
}

int cell_major(Orientation o) { return o.layout_.x == 0 ? o.cell.x : o.cell.y; }

// Sample indices k (u = k * sample_spacing) whose texel lies in the sub-image texels `lo` to `hi`
// (inclusive; major, minor); empty when x > y.
ivec2 samples_within(Orientation o, int line, ivec2 lo, ivec2 hi) {
    int M = o.layout_.y;
    int c = line * o.layout_.z + o.layout_.w;     // fixed-point row at u = 0
    int u_lo = lo.x, u_hi = hi.x;
    int bottom = lo.y * FIX_ONE, top = (hi.y + 1) * FIX_ONE;   // need bottom <= c + M*u < top
    if (M > 0) {
        u_lo = max(u_lo, floor_div(bottom - c + M - 1, M));
        u_hi = min(u_hi, floor_div(top - 1 - c, M));
    } else if (M < 0) {
        int m = -M;
        u_lo = max(u_lo, floor_div(c - top + m, m));
        u_hi = min(u_hi, floor_div(c - bottom, m));
    } else if (c < bottom || c >= top) {
        return ivec2(1, 0);
    }
    int s = u_sample_spacing;
    return ivec2(floor_div(u_lo - o.cell.z + s - 1, s), floor_div(u_hi - o.cell.z, s));
}

// The line's samples inside the input.
ivec2 line_samples(Orientation o, int line) { return samples_within(o, line, ivec2(0), major_minor_size(o) - 1); }

// The line's receivers inside the output (the guard band's only warm up the stacks).
ivec2 output_samples(Orientation o, int line) {
    ivec2 lo = ivec2(floor_div(u_guard - o.cell.x + INTERLEAVE - 1, INTERLEAVE),
                     floor_div(u_guard - o.cell.y + INTERLEAVE - 1, INTERLEAVE));
    ivec2 hi = ivec2(floor_div(u_guard + u_output_size.x - 1 - o.cell.x, INTERLEAVE),
                     floor_div(u_guard + u_output_size.y - 1 - o.cell.y, INTERLEAVE));
    return o.layout_.x == 0 ? samples_within(o, line, lo, hi) : samples_within(o, line, lo.yx, hi.yx);
}

bool in_output(ivec2 texel) {
    ivec2 q = texel - u_guard;
    return all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, u_output_size));
}

// Records are interleaved per pixel: the gather reads a pixel's orientations from one cache line.
// The cosine estimator stores (occlusion, measure); the others only their obscurance (the
// measure is 1), which halves the sweep's and the gather's memory traffic.
#if BENT_NORMALS
// (occlusion, measure, unoccluded moment along e, along the forward sweep's side w) x np_len
#define Record vec4
Record make_record(float occlusion, float measure) { return vec4(occlusion, measure, 0.0, 0.0); }
vec2 unpack_record(Record r) { return r.xy; }
#elif ESTIMATOR == 2
#define Record vec2
Record make_record(float occlusion, float measure) { return vec2(occlusion, measure); }
vec2 unpack_record(Record r) { return r; }
#else
#define Record float
Record make_record(float occlusion, float measure) { return occlusion; }
vec2 unpack_record(Record r) { return vec2(r, 1.0); }
#endif
// A pixel holds one record per orientation of its own direction set.
// The unit vector in a line's slice at p, perpendicular to e, toward the texel offset `side`.
vec3 slice_side(vec2 centre, vec3 p, vec3 e, vec2 side) {
    vec3 q = view_position(centre + side, p.z) - p;
    vec3 d = q - e * dot(q, e);
    float dl = length(d);
    return dl > 0.0 ? d / dl : vec3(0.0);
}

// The records buffer holds a band of output rows (all of them unless the frame's records exceed
// GL_MAX_SHADER_STORAGE_BLOCK_SIZE: then the sweep and the gather run once per band).
bool in_records(ivec2 texel) {
    int row = texel.y - u_guard - u_record_rows.x;
    return row >= 0 && row < u_record_rows.y;
}

int record_index(int slot, ivec2 texel) {
    ivec2 q = texel - u_guard;
    return ((q.y - u_record_rows.x) * u_output_size.x + q.x) * u_set_size + slot;
}

// Orientation of a global line index (lines of all orientations are numbered consecutively).
int orientation_of_line(int global_line) {
    int o = 0;
    for (int i = 1; i < u_orientation_count; ++i)
        if (global_line >= orientations[i].extent.y) o = i;
    return o;
}

bool same_surface(float z, float z2) { return abs(1.0 - z2 / z) < u_depth_tolerance; }


// Three texels in a row lie on one plane when their successive steps of affine depth agree
// to PLANE_CONTINUITY (exactly, up to rounding, for a plane; a plane receding to the horizon
// changes depth by more than any relative tolerance from one row to the next).
bool continues_plane(float a0, float a1, float a2) {
    float d1 = a1 - a0, d2 = a2 - a1;
    return abs(d2 - d1) <= PLANE_CONTINUITY * max(abs(d1), abs(d2));
}

// The surface slope of a texel toward a neighbour: the change of affine depth per texel along
// the texel's own surface. Toward a neighbour that continues the surface (depth within the
// relative tolerance: across a convex edge the chord stays inside the solid, where extending
// one face would raise a lip above the other; or one plane with a third texel: a plane receding
// to the horizon changes depth by more than any tolerance from one row to the next) the slope
// is the step to it; else, when the other side continues the surface, that side's step
// (extrapolated: at sky, a silhouette or the input's edge); else 0 (the texel's own depth).
// Evaluated where a line needs it, so that no stage stores it for every texel and direction.
float depth_at(ivec2 t, out bool ok, out float z) {
    ok = all(greaterThanEqual(t, ivec2(0))) && all(lessThan(t, u_input_size));
    z = ok ? fetch_z(t) : SKY_Z;
    ok = ok && !is_sky(z);
    return ok ? affine_depth(z) : 0.0;
}

float slope_toward(ivec2 texel, ivec2 dir, float z, float a) {
    bool out_ok, in_ok, out2_ok, in2_ok;
    float z_out, z_in, z_out2, z_in2;
    float a_out = depth_at(texel + dir, out_ok, z_out);
    if (out_ok && same_surface(z, z_out)) return a_out - a;
    float a_in = depth_at(texel - dir, in_ok, z_in);
    float a_out2 = depth_at(texel + 2 * dir, out2_ok, z_out2);
    if (out_ok && ((in_ok && continues_plane(a_in, a, a_out)) || (out2_ok && continues_plane(a, a_out, a_out2))))
        return a_out - a;
    if (!in_ok) return 0.0;
    if (same_surface(z, z_in)) return a - a_in;
    float a_in2 = depth_at(texel - 2 * dir, in2_ok, z_in2);
    return in2_ok && continues_plane(a_in2, a_in, a) ? a - a_in : 0.0;
}

// The line's point at 16.16 minor `position` (line_position) and the major coordinate of
// input `texel`, on that texel's surface (not sky; |position - its minor index| < 1 texel;
// `axis`: the line's major axis): exactly on the line, so that the points of one line are coplanar with the eye, as
// the slice geometry assumes, its depth following the texel's surface (slope_toward) to there;
// SKY_Z past a receding plane's horizon. Returns its view z and its position in input-texel
// coordinates in `centre`. `z`: the texel's own view z (fetch_z), which the caller has read.
float line_sample(int axis, ivec2 texel, int position, float z, out vec2 centre) {
    int x = axis == 0 ? texel.x : texel.y, row = axis == 0 ? texel.y : texel.x;
    float minor = float(position - FIX_ONE / 2) / float(FIX_ONE);    // texel-index coordinate
    centre = (axis == 0 ? vec2(float(x), minor) : vec2(minor, float(x))) + 0.5;
    float offset = minor - float(row);
    if (offset == 0.0) return z;
    float a = affine_depth(z);
    ivec2 toward = (axis == 0 ? ivec2(0, 1) : ivec2(1, 0)) * (offset > 0.0 ? 1 : -1);   // along the minor axis
    float e = a + abs(offset) * slope_toward(texel, toward, z, a);
    // Past a receding plane's horizon the line's position sees no plane: sky.
    return u_proj_w.x != 0.0 && !(e * a > 0.0) ? SKY_Z : from_affine(e);
}
