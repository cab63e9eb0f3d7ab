// Pass 2 (sweep): one invocation walks one segment of a line (lsao_gl/segments.py) forward and
// then backward, keeping a bounded stack of occluders, and writes each receiver's (occlusion,
// measure) for this orientation.
//
// SWEEP_STATE 1: the state stage before it. The stack's upkeep (push, extend a straight piece,
//            ring eviction, the largest mode's pops at each sample) never reads a receiver's
//            result, so one invocation per (line, direction) runs the upkeep alone along the
//            line and stores the stack at every segment boundary; each segment resumes from
//            there and computes exactly what an uninterrupted walk computes.
// SEGMENTED  0 when every line is one segment: no checkpoints (the paper's one line each).
// ESTIMATOR  0 paper   : depth only, the paper's fixed tangent; value t + sum F (c_i - c_prev)
//            1 horizon : the receiver's tangent in the slice (sin h - sin t, as HBAO)
//            2 cosine  : the cosine-weighted slice integral with the projected normal (GTAO's),
//                        exact per slice for a given set of horizons
// OCCLUDERS  0 largest : the paper's stack: pop what the entry below dominates, use the top
//                        only (O(1))
//            1 stack   : the stack is the polyline of the line's surface behind the receiver,
//                        nothing popped; straight runs are one piece, so a plane costs one
//                        entry. Walk it: each vertex that rises above the horizon so far covers
//                        the directions between the two, each weighted by the falloff at its
//                        own hit on the piece leading to the vertex (a depth discontinuity
//                        breaks the polyline: there the vertex's own distance is used)
// NORMALS    0 none, 1 the app's normal texture, 2 reconstructed from depth (normals.comp)
// THICKNESS  0 the depth buffer's infinite thickness; 1 (absolute) / 2 (relative) a slab prior:
//            the polyline breaks at steps deeper than the slab that the surface's slope does
//            not explain
// BENT_NORMALS 1: the records also carry the unoccluded directions' moments (gather.comp)
// COUNT_WORK 1 (benchmarks): count the work done into the Counters buffer (LSAOPass.work_counts)
#version 430
#ifndef THICKNESS
#define THICKNESS 0
#endif
#ifndef COUNT_WORK
#define COUNT_WORK 0
#endif
#ifndef OCCLUDER_SAMPLES
#define OCCLUDER_SAMPLES INTERLEAVE
#endif
layout(local_size_x = 64) in;
#include "core/lines.glsl"

#if NORMALS == 1
layout(binding = UNIT_INPUT) uniform sampler2D u_normals;
uniform int u_normals_unorm;   // 1: stored as n * 0.5 + 0.5
#elif NORMALS == 2
layout(std430, binding = BINDING_NORMALS) readonly buffer Normals { vec4 normals[]; };
#endif
layout(std430, binding = BINDING_RECORDS) buffer Records { Record records[]; };
// [j] j < u_total_lines: (first checkpoint item, segments) of line j;
// [u_total_lines + i]: (global line, segment) of invocation i.
layout(std430, binding = BINDING_SEGMENTS) readonly buffer Segments { ivec2 segments[]; };
#if SEGMENTED
// Per (direction, item): slot 0 = (count, -, -, -), slots 1..count = the live entries, top first.
layout(std430, binding = BINDING_CHECKPOINTS) buffer Checkpoints { vec4 checkpoints[]; };
#endif

// The paper's pop criterion, without the receiver's normal: with a weight that is zero for
// coplanar points, collinear points would pop each other while sweeping a wall and the wall
// points later floor receivers need would be gone.
#if ESTIMATOR == 0
const float POP_TANGENT = FIXED_TANGENT;   // the paper's rule
#else
const float POP_TANGENT = -1.0;            // (cos to eye + 1) * F
#endif

#if COUNT_WORK
// [stage * WORK_COUNTS + k], stage 0 the sweep, 1 the state stage; k as constants.WORK_COUNTERS names them.
layout(std430, binding = BINDING_COUNTERS) buffer Counters { uint counters[]; };
uint work[WORK_COUNTS];
#define COUNT(k) work[k] += 1u
#else
#define COUNT(k)
#endif

struct Occluder { float elevation; float weight; float dist; };

Occluder occluder(vec3 o, vec3 p, vec3 e) {
    vec3 v = o - p;
    float dist = length(v);
    // A coincident point has no direction: it neither occludes nor dominates.
    if (!(dist > 1.0e-7 * (1.0 + length(p)))) return Occluder(-1.0, 0.0, 0.0);
    float c = dot(v, e) / dist;
    return Occluder(c, max(0.0, c - POP_TANGENT) * falloff(dist), dist);
}

vec3 receiver_normal(ivec2 texel) {
#if NORMALS == 1
    vec3 n = texelFetch(u_normals, texel, 0).xyz;
    return u_normals_unorm == 1 ? n * 2.0 - 1.0 : n;
#elif NORMALS == 2
    return normals[texel.y * u_input_size.x + texel.x].xyz;
#else
    return vec3(0.0);
#endif
}


// A receiver on the line, moved along its own tangent plane (the plane of its texel's centre
// and normal) rather than along the depth buffer: wherever the line passes within its texel,
// the receiver stays on its surface (across an edge the depth buffer's surface is another
// one, which its own surface would see as an occluder). Its line point where the view ray meets
// the plane only far from the texel (near the plane's horizon).
vec3 on_tangent_plane(ivec2 texel, float texel_z, vec3 n, vec2 centre, vec3 p) {
    vec3 anchor = view_position_at(texel, texel_z);
    vec3 along = view_position(centre, p.z - 1.0) - p;        // the view ray through the line point
    float across = dot(n, along);
    if (!(abs(across) > 1.0e-3 * length(n) * length(along))) return p;
    vec3 q = p + along * (dot(n, anchor - p) / across);
    // Near a plane's horizon the ray meets it far away (or behind the eye): keep the line point.
    return abs(q.z - anchor.z) <= 0.5 * abs(anchor.z) ? q : p;
}

// The receiver's normal in the slice frame: (a, b) = its components along e and along w.
// A normal facing away from the viewer marks a back face (the inside of a surface seen through
// a hole or crack): the side it faces is hidden from the depth buffer, so it receives no
// occlusion (`hidden`); its slice normal is taken as edge-on.
vec2 slice_normal(vec3 n, vec3 e, vec3 w, out bool hidden) {
    float nl = length(n);
    hidden = dot(n, e) < 0.0;
    if (!(nl > 0.0) || w == vec3(0.0)) return vec2(1.0, 0.0);
    return vec2(max(dot(n, e) / nl, 1.0e-3), dot(n, w) / nl);
}

// Directions in the slice are cosines c to e, on the occluders' side. The measure of lo..hi:
// d c (ESTIMATOR 0/1); cos(theta - gamma) d c for the cosine-weighted slice (ESTIMATOR 2),
// with (cos gamma, sin gamma) = the projected normal's frame `cg`.
float density(float c, vec2 cg) {
#if ESTIMATOR == 2
    return c * cg.x + sqrt(max(0.0, 1.0 - c * c)) * cg.y;
#else
    return 1.0;
#endif
}

// Antiderivative over the cosine of the measure above (exact; for the open slice and vertices).
float measure_to(float c, vec2 cg) {
#if ESTIMATOR == 2
    float s = sqrt(max(0.0, 1.0 - c * c));
    return 0.5 * cg.x * c * c + 0.5 * cg.y * (c * s - acos(clamp(c, -1.0, 1.0)));
#else
    return c;
#endif
}

// The falloff at hit distances t = |area / cross| (falloff(t) with one division, not two: the
// pieces' integrals are the walk's costliest arithmetic). A direction parallel to the piece
// (cross 0) never hits it: 0, where the falloff of a far hit tends (and no inf or denormal
// from a division by ~0: slow on CPUs, and on every plane, whose own piece lies along the
// receiver's tangent); a receiver on the piece's line (area 0) is at distance 0.
vec2 hit_falloff(vec2 area, vec2 cross_dir) {
    vec2 a2 = area * area, rc2 = u_radius * u_radius * cross_dir * cross_dir;
#if FALLOFF_QUADRATIC
    return mix(max(vec2(0.0), 1.0 - a2 / max(rc2, vec2(1.0e-37))), vec2(1.0), equal(a2, vec2(0.0)));
#else
    return mix(rc2 / max(rc2 + a2, vec2(1.0e-37)), vec2(1.0), equal(a2, vec2(0.0)));
#endif
}

// Falloff-weighted measure of the directions lo..hi toward the straight piece from a to b,
// both in slice coordinates (along w, along e) relative to the receiver: each direction's hit
// distance is exact; two-point Gauss over the directions.
float piece_occlusion(vec2 a, vec2 b, float lo, float hi, vec2 cg) {
    vec2 m = b - a;
    float area = a.x * m.y - a.y * m.x;              // hit t = area / cross(direction, m)
    float half_width = 0.5 * (hi - lo), mid = 0.5 * (hi + lo);
    vec2 c = vec2(mid - half_width * GAUSS_NODE, mid + half_width * GAUSS_NODE);
    vec2 cross_dir = sqrt(max(vec2(0.0), 1.0 - c * c)) * m.y - c * m.x;
    vec2 f = hit_falloff(vec2(area), cross_dir);
    return (f.x * density(c.x, cg) + f.y * density(c.y, cg)) * half_width;
}

#if BENT_NORMALS
// Antiderivatives over the cosine of c dmu and s dmu (s = sqrt(1 - c^2), dmu = density dc):
// the moments of the slice's directions along e and along w, for the bent normal.
vec2 moments_to(float c, vec2 cg) {
    float s = sqrt(max(0.0, 1.0 - c * c));
    float s3 = s * s * s;
    return vec2(cg.x * c * c * c - cg.y * s3, cg.y * (3.0 * c - c * c * c) - cg.x * s3) / 3.0;
}

// piece_occlusion's moments: the same nodes and hits, weighted by the direction (c, s).
vec2 piece_moments(vec2 a, vec2 b, float lo, float hi, vec2 cg) {
    vec2 m = b - a;
    float area = a.x * m.y - a.y * m.x;
    float half_width = 0.5 * (hi - lo), mid = 0.5 * (hi + lo);
    vec2 c = vec2(mid - half_width * GAUSS_NODE, mid + half_width * GAUSS_NODE);
    vec2 s = sqrt(max(vec2(0.0), 1.0 - c * c));
    vec2 cross_dir = s * m.y - c * m.x;
    vec2 f = hit_falloff(vec2(area), cross_dir) * vec2(density(c.x, cg), density(c.y, cg));
    return vec2(dot(f, c), dot(f, s)) * half_width;
}
#endif

#if THICKNESS
float slab_thickness(vec3 q) {
#if THICKNESS == 2
    return u_thickness * (u_proj_w.x == 0.0 ? -q.z : length(q));   // of the distance along the ray
#else
    return u_thickness;
#endif
}
#endif

// xyz: view position; w = 1 where the entry continues the surface of the entry below it.
// A ring of `count` live entries, the newest at `top`. Every sample reads the newest entry and
// the one below it, so those two live in registers: a private array indexed per invocation is a
// gather and a scatter per access on a CPU renderer. stack[top] is written only when a newer
// entry is pushed (until then only `newest` holds it); the walk reads the array below the top.
vec4 stack[STACK_CAPACITY];
vec4 newest = vec4(0.0);     // the entry at top
vec4 second = vec4(0.0);     // the entry below it (when count > 1)
int count = 0;
int top = 0;

void push(vec4 entry) {
    stack[top] = newest;                 // the old top joins the array (unread when count was 0)
    second = newest;
    top = (top + 1) % STACK_CAPACITY;    // a full ring overwrites its oldest entry (graceful overflow)
    newest = entry;
    count = min(count + 1, STACK_CAPACITY);
}

#if SEGMENTED
int checkpoint_slot(int direction, int slot, int item) {
    return (direction * (STACK_CAPACITY + 1) + slot) * u_segment_count + item;
}

void store_stack(int direction, int item) {
    checkpoints[checkpoint_slot(direction, 0, item)] = vec4(float(count));
    for (int i = 0; i < count; ++i)
        checkpoints[checkpoint_slot(direction, i + 1, item)] = i == 0 ? newest : stack[(top - i + STACK_CAPACITY) % STACK_CAPACITY];
}

// The ring's rotation does not matter: the oldest entry lands in slot 0, which is what the next
// push overwrites when the ring is full, as in the uninterrupted walk.
void load_stack(int direction, int item) {
    count = int(checkpoints[checkpoint_slot(direction, 0, item)].x);
    top = max(count - 1, 0);
    for (int i = 0; i < count; ++i)
        stack[count - 1 - i] = checkpoints[checkpoint_slot(direction, i + 1, item)];
    newest = stack[top];
    second = stack[(top + STACK_CAPACITY - 1) % STACK_CAPACITY];
}
#endif

// The input texel of the line's sample `step` input texels along the major axis from its
// cell's first texel (SKY_Z outside the input): a receiver (phase 0) is its sub-image texel, an
// occluder-only sample between two receivers the input texel nearest to the line.
float sample_at(Orientation o, int line, int step, int phase, out ivec2 texel, out int position) {
    position = line_position(o, line, step);
    if (phase == 0) {
        int u = step / INTERLEAVE;
        texel = texel_of(o, u, line_row(o, line, u));
        return fetch_z(texel);
    }
    int row = floor_div(position, FIX_ONE), x = step + cell_major(o);
    texel = o.layout_.x == 0 ? ivec2(x, row) : ivec2(row, x);
    return row >= 0 && row < (o.layout_.x == 0 ? u_input_size.y : u_input_size.x) ? fetch_z(texel) : SKY_Z;
}

// Whether a line point p (view z `z`, on input texel `texel`) continues the surface of the
// stack's newest entry: its depth agrees and, with a thickness prior, the step is no gap.
bool links_to_newest(vec3 p, float z, ivec2 texel) {
#if OCCLUDERS == 1
    bool link = count > 0 && same_surface(z, newest.z);
#if THICKNESS
    // A step deeper than the slab along the view ray is a gap, not a surface (a thin
    // occluder and what lies behind it), unless p's own slope to the ray explains it (a
    // surface seen grazing makes such steps). Without normals the depth alone decides.
    if (link) {
        vec3 e_line = toward_eye(p);
        vec3 step = p - newest.xyz;
        float along = abs(dot(step, e_line));
        if (along > slab_thickness(p)) {
            vec3 n = receiver_normal(texel);
            float c = abs(dot(n, e_line)), s2 = max(dot(n, n) - c * c, 0.0);
            float across = sqrt(max(dot(step, step) - along * along, 0.0));
            link = s2 > 0.0 && along * c <= GRAZING_SLOPE * across * sqrt(s2);
        }
    }
#endif
    return link;
#else
    return false;
#endif
}

// Whether a linked p extends the newest straight piece (its direction within STRAIGHT_SINE).
bool extends_piece(vec3 p, bool link) {
    if (!(link && count > 1 && newest.w > 0.5)) return false;
    vec3 d1 = newest.xyz - second.xyz;
    vec3 d2 = p - newest.xyz;
    return dot(d1, d2) > 0.0 && length(cross(d1, d2)) <= STRAIGHT_SINE * length(d1) * length(d2);
}

// The stack's upkeep for a line point: extend the straight piece, or push p.
void add_to_stack(vec3 p, bool link) {
    if (extends_piece(p, link)) newest.xyz = p;
    else push(vec4(p, link ? 1.0 : 0.0));
}

#if OCCLUDERS == 0
// The paper's maintenance: pop the top while the entry below dominates it at p; the top after.
Occluder pop_dominated(vec3 p, vec3 e) {
    Occluder best = Occluder(-1.0, 0.0, 0.0);
    if (count > 0) best = occluder(newest.xyz, p, e);
    while (count > 1) {
        int below = (top + STACK_CAPACITY - 1) % STACK_CAPACITY;
        Occluder b = occluder(stack[below].xyz, p, e);
        if (!(b.elevation >= best.elevation && b.weight >= best.weight)) break;
        top = below;
        --count;
        newest = stack[top];
        best = b;
    }
    return best;
}
#endif

// An occluder-only sample between two receivers: the `phase`-th after the earlier one.
void occluder_sample(Orientation o, int line, int step, int phase) {
    ivec2 texel;
    int position;
    float z = sample_at(o, line, step, phase, texel, position);
    if (is_sky(z)) return;
    COUNT(WORK_SAMPLES);
    vec2 centre;
    int axis = o.layout_.x;
    float line_z = line_sample(axis, texel, position, z, centre);
    if (is_sky(line_z)) return;
    vec3 p = view_position(centre, line_z);
#if OCCLUDERS == 0
    pop_dominated(p, toward_eye(p));
#endif
    add_to_stack(p, links_to_newest(p, line_z, texel));
}

#if !SWEEP_STATE
// A receiver against the stack as it stands: its record for this orientation and direction.
// line_point: its point on the line, at input-texel position `centre`, on `texel` (view z
// texel_z). best: the paper's top occluder there (OCCLUDERS 0).
void receive(int slot, int sign, vec2 side, ivec2 texel, float texel_z, vec2 centre, vec3 line_point,
             Occluder best) {
#if ESTIMATOR != 0
    vec3 n = receiver_normal(texel);
    vec3 p = on_tangent_plane(texel, texel_z, n, centre, line_point);
#else
    vec3 p = line_point;
#endif
    vec3 e = toward_eye(p);
#if ESTIMATOR != 0 || OCCLUDERS == 1
    best = count > 0 ? occluder(newest.xyz, p, e) : Occluder(-1.0, 0.0, 0.0);   // at the receiver's point
    vec3 w = slice_side(centre, p, e, side);
#endif
    bool hidden = false;
#if ESTIMATOR == 0
    float np_len = 1.0, tangent = FIXED_TANGENT;
#else
    vec2 ab = slice_normal(n, e, w, hidden);
    float np_len = length(ab);
    float tangent = -ab.y / np_len;
#endif
    // The projected normal lies at the tangent's angle minus 90 degrees.
    vec2 cg = vec2(sqrt(max(0.0, 1.0 - tangent * tangent)), -tangent);
    float horizon = tangent;       // cosine of the highest direction blocked so far
    float occlusion = 0.0;
#if BENT_NORMALS
    vec2 moments = vec2(0.0);       // of the occluded directions, along e and w
#endif
#if OCCLUDERS == 1
    int walk = hidden ? 0 : count;
#else
    int walk = hidden ? 0 : min(count, 1);
#endif
    int entry = top;
    Occluder occ = best;
    vec4 vertex = newest;       // then one private-array read per step: they are costly
    bool linked = vertex.w > 0.5;   // the piece from this vertex to the one below
    vec2 at = vec2(0.0), newer = vec2(0.0);   // slice coordinates: this vertex, the one above
    COUNT(WORK_RECEIVERS);
    for (int i = 0; i < walk; ++i) {
        COUNT(WORK_VERTICES_WALKED);
        bool piece = i > 0 && linked;
        if (i > 0) {
            entry = (entry + STACK_CAPACITY - 1) % STACK_CAPACITY;
            vertex = stack[entry];
            linked = vertex.w > 0.5;
            occ = occluder(vertex.xyz, p, e);
        }
#if OCCLUDERS == 1
        newer = at;
        at = vec2(dot(vertex.xyz - p, w), occ.elevation * occ.dist);
#endif
        if (occ.dist == 0.0 || !(occ.elevation > horizon)) continue;
        COUNT(WORK_VERTICES_RISING);
#if OCCLUDERS == 1
        if (piece) {
            occlusion += piece_occlusion(newer, at, horizon, occ.elevation, cg);
#if BENT_NORMALS
            moments += piece_moments(newer, at, horizon, occ.elevation, cg);
#endif
        } else
#endif
        {
            occlusion += falloff(occ.dist) * (measure_to(occ.elevation, cg) - measure_to(horizon, cg));
#if BENT_NORMALS
            moments += falloff(occ.dist) * (moments_to(occ.elevation, cg) - moments_to(horizon, cg));
#endif
        }
        horizon = occ.elevation;
    }
    int idx = record_index(slot, texel);
#if BENT_NORMALS
    // The backward side is exactly -w of the forward one (view_position is affine in
    // the texel centre at a fixed z): its w moment enters with the sweep's sign.
    vec2 open_moments = moments_to(1.0, cg) - moments_to(tangent, cg) - moments;
    Record record = np_len * vec4(occlusion, measure_to(1.0, cg) - measure_to(tangent, cg),
                                  open_moments.x, float(sign) * open_moments.y);
    records[idx] = sign > 0 ? record : records[idx] + record;
#elif ESTIMATOR == 2
    vec2 record = np_len * vec2(occlusion, measure_to(1.0, cg) - measure_to(tangent, cg));
    records[idx] = sign > 0 ? record : records[idx] + record;   // both sides add up
#else
    float value = tangent + occlusion;                     // the paper's per-side value
    records[idx] = sign > 0 ? value : clamp(records[idx] + value, 0.0, 2.0) * 0.5;
#endif
}
#endif

// The first and last steps of the forward walk's receivers that are not sky (x > y: none yet).
// The backward walk covers only these: past them it would step through sky, which changes
// neither the stack nor any record. (The backward walk updates them too, unread after it.)
ivec2 surface_steps = ivec2(1 << 30, -(1 << 30));

// Receivers `first_k` to `last_k` of the line (sign = +1 forward, k increasing; -1 backward),
// each after the samples between it and the receiver before it, continuing the stack as it
// stands. Receivers are the line's sub-image texels, every INTERLEAVE * sample_spacing input
// texels; the input texels between two of them (none when the input is one cell) are
// occluders only, so that no surface detail between a cell's texels is lost. A receiver's
// iteration sweeps those before it in a short inner loop (a flat loop alternating receivers
// and occluder samples ran the receiver's whole body masked, and was slower on a CPU renderer).
// `line_start`: the line's first receiver this way (none before it). A sky receiver takes the
// samples after it with it.
void sweep(Orientation o, int slot, int line, int first_k, int last_k, int line_start, int sign) {
    int axis = o.layout_.x;
    vec2 side = -float(sign) * o.direction.xy;      // where earlier samples lie, in texels
    int period = INTERLEAVE * sign * u_sample_spacing, stride = period / OCCLUDER_SAMPLES;
    int first = INTERLEAVE * receiver_u(o, first_k);
    int last = INTERLEAVE * receiver_u(o, last_k);
    ivec2 texel;
    int position;
#if OCCLUDER_SAMPLES > 1
    // whether the receiver before this one is a surface's (its samples after it count)
    bool after_surface = first_k != line_start && !is_sky(sample_at(o, line, first - period, 0, texel, position));
#endif
    for (int step = first; step != last + period; step += period) {
#if OCCLUDER_SAMPLES > 1
        if (after_surface)
            for (int j = 1; j < OCCLUDER_SAMPLES; ++j) occluder_sample(o, line, step - period + j * stride, j);
#endif
        float z = sample_at(o, line, step, 0, texel, position);
        // Skip a run of sky receivers in this tight loop rather than in the full step below:
        // the step after the loop is then the same kind of sample on every line of a SIMD group.
        while (is_sky(z) && step != last) {
            COUNT(WORK_SKY_STEPS);
            step += period;
            z = sample_at(o, line, step, 0, texel, position);
        }
        if (is_sky(z)) break;
#if OCCLUDER_SAMPLES > 1
        after_surface = true;
#endif
#if !SWEEP_STATE
        surface_steps = ivec2(min(surface_steps.x, step), max(surface_steps.y, step));
#endif
        COUNT(WORK_SAMPLES);
        vec2 centre;
        float line_z = line_sample(axis, texel, position, z, centre);
        if (is_sky(line_z)) {
            // The line passes beyond its texel's horizon: it sees sky there. A receiver's record
            // says nothing (zero weight in the gather: V = 1 where no orientation says more).
#if !SWEEP_STATE
            if (in_output(texel) && in_records(texel) && sign > 0)
                records[record_index(slot, texel)] = make_record(0.0, 0.0);
#endif
            continue;
        }
        vec3 p = view_position(centre, line_z);
        Occluder best = Occluder(-1.0, 0.0, 0.0);
#if OCCLUDERS == 0
        best = pop_dominated(p, toward_eye(p));
#endif
#if !SWEEP_STATE
        if (in_output(texel) && in_records(texel)) receive(slot, sign, side, texel, z, centre, p, best);
#endif
        add_to_stack(p, links_to_newest(p, line_z, texel));
    }
}

void store_work() {
#if COUNT_WORK
    for (int k = 0; k < WORK_COUNTS; ++k)
        if (work[k] > 0u) atomicAdd(counters[SWEEP_STATE * WORK_COUNTS + k], work[k]);
#endif
}

void start_work() {
#if COUNT_WORK
    for (int k = 0; k < WORK_COUNTS; ++k) work[k] = 0u;
#endif
}

int flat_invocation() {
    int group = scrambled_group();
    return group < 0 ? -1 : group * int(gl_WorkGroupSize.x) + int(gl_LocalInvocationID.x);
}

#if SWEEP_STATE
// One invocation per (line, direction): the upkeep alone, storing the stack at each boundary.
void main() {
    int index = flat_invocation();
    if (index < 0 || index >= 2 * u_total_lines) return;
    start_work();
    int direction = index / u_total_lines;
    int global_line = index - direction * u_total_lines;
    ivec2 line_segments = segments[global_line];     // (first item, count)
    if (line_segments.y < 2) return;
    int orientation = orientation_of_line(global_line);
    Orientation o = orientations[orientation];
    int line = global_line - o.extent.y;
    ivec2 ks = line_samples(o, line);
    ivec2 kr = output_samples(o, line);
    if (kr.x > kr.y) return;     // no receiver of the line has a record: its segments return too
    for (int s = 0; s + 1 < line_segments.y; ++s) {
        // a segment wholly past the output's last receiver (before its first, backward) returns
        // at once: it needs no checkpoint
        if (direction == 0) {
            int k0 = ks.x + s * u_segment_length;
            if (k0 + u_segment_length > kr.y) break;
            sweep(o, o.cell.w, line, k0, k0 + u_segment_length - 1, ks.x, 1);
            store_stack(0, line_segments.x + s + 1);
        } else {
            int k1 = ks.x + (line_segments.y - 1 - s) * u_segment_length;   // this segment's first sample
            if (k1 - 1 < kr.x) break;
            sweep(o, o.cell.w, line, min(k1 + u_segment_length - 1, ks.y), k1, ks.y, -1);
            store_stack(1, line_segments.x + line_segments.y - 2 - s);
        }
    }
    store_work();
}
#else
// One invocation per segment: forward from the stack stored at its start, then backward from
// the one stored at its end (a line's first and last segments start those walks empty).
void main() {
    int index = flat_invocation();
    if (index < 0 || index >= u_segment_count) return;
    start_work();
    ivec2 task = segments[u_total_lines + index];    // (global line, segment)
    int orientation = orientation_of_line(task.x);
    Orientation o = orientations[orientation];
    int line = task.x - o.extent.y;
    ivec2 ks = line_samples(o, line);
    int k0 = ks.x + task.y * u_segment_length;
    int k1 = min(k0 + u_segment_length - 1, ks.y);
    // Past the output's last receiver the forward walk, and before its first the backward walk,
    // would only keep up a stack that no record reads (the guard band's lines and ends).
    ivec2 kr = output_samples(o, line);
    if (max(k0, kr.x) > min(k1, kr.y)) return;
#if SEGMENTED
    int item = segments[task.x].x + task.y;
    if (task.y > 0) load_stack(0, item);
#endif
    int forward_end = min(k1, kr.y);
    sweep(o, o.cell.w, line, k0, forward_end, ks.x, 1);
    if (surface_steps.x <= surface_steps.y) {
        // the backward walk starts at the segment's last surface receiver, past the forward's end too
        ivec2 texel;
        int position;
        for (int k = k1; k > forward_end; --k) {
            int step = INTERLEAVE * receiver_u(o, k);
            if (!is_sky(sample_at(o, line, step, 0, texel, position))) {
                surface_steps.y = step;
                break;
            }
        }
        count = 0;
        top = 0;
#if SEGMENTED
        if (k1 < ks.y) load_stack(1, item);
#endif
        // receiver k's step is INTERLEAVE * receiver_u(k), increasing with k
        int first = INTERLEAVE * receiver_u(o, k0), period = INTERLEAVE * u_sample_spacing;
        int start = k0 + (surface_steps.y - first) / period;
#if OCCLUDER_SAMPLES > 1
        // the occluder-only samples after the next segment's first receiver enter this walk's stack
        if (k1 < ks.y) start = k1;
#endif
        int end = max(k0 + (surface_steps.x - first) / period, kr.x);
        if (start >= end) sweep(o, o.cell.w, line, start, end, ks.y, -1);
    }
    store_work();
}
#endif
