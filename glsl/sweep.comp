// Pass 2 (sweep): one invocation walks one line forward and then backward, keeping a bounded
// stack of occluders, and writes each receiver's (occlusion, measure) for this orientation.
//
// ESTIMATOR  0 paper   : depth only, the paper's fixed tangent; value t + sum F (c_i - c_prev)
//            1 horizon : the receiver's tangent in the slice (sin h - sin t, as HBAO)
//            2 cosine  : the cosine-weighted slice integral with the projected normal (GTAO's),
//                        exact per slice for a given set of horizons
// OCCLUDERS  0 largest : the top of the stack only (O(1), the paper)
//            1 stack   : walk the stack, each occluder that rises above the previous one
//                        covering the directions between the two horizons (piecewise first hit)
// NORMALS    0 none, 1 the app's normal texture, 2 reconstructed from depth (normals.comp)
#version 430
layout(local_size_x = 64) in;
#include "common.glsl"

#if NORMALS == 1
layout(binding = 1) uniform sampler2D u_normals;
uniform int u_normals_unorm;   // 1: stored as n * 0.5 + 0.5
#elif NORMALS == 2
layout(std430, binding = 3) readonly buffer Normals { vec4 normals[]; };
#endif
layout(std430, binding = 0) buffer Records { Record records[]; };
uniform int u_total_lines;

const float FIXED_TANGENT = -0.85;
const float HALF_PI = 1.57079632679490;
// The pop criterion's tangent never depends on the receiver's normal: with a weight that is
// zero for coplanar points, collinear points would pop each other while sweeping a wall and
// the wall points later floor receivers need would be gone.
#if ESTIMATOR == 0
const float POP_TANGENT = FIXED_TANGENT;   // the paper's rule
#else
const float POP_TANGENT = -1.0;            // (cos to eye + 1) * F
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

// The receiver's slice frame on the side the occluders come from: (a, b) = the normal's
// components along the view vector and along the side direction.
vec2 slice_normal(ivec2 texel, vec2 centre, vec3 p, vec3 e, vec2 side) {
    vec3 n = receiver_normal(texel);
    vec3 q = view_position(centre + side, p.z) - p;
    vec3 d = q - e * dot(q, e);
    float dl = length(d), nl = length(n);
    if (!(dl > 0.0) || !(nl > 0.0)) return vec2(1.0, 0.0);
    return vec2(max(dot(n, e) / nl, 1.0e-3), dot(n, d / dl) / nl);   // a normal facing away is edge-on
}

// Antiderivative of cos(theta - gamma) sin(theta): the cosine-weighted slice measure.
float slice_measure(float theta, float gamma) {
    return -0.25 * cos(2.0 * theta - gamma) + 0.5 * theta * sin(gamma);
}

vec3 stack[STACK_CAPACITY];

// One direction over the line; sign = +1 forward (k increasing), -1 backward.
void sweep(Orientation o, int orientation, int line, ivec2 ks, int sign) {
    int count = 0;
    int top = 0;
    vec2 side = -float(sign) * o.direction.xy;      // where earlier samples lie, in texels
    int k_end = sign > 0 ? ks.y + 1 : ks.x - 1;
    for (int k = sign > 0 ? ks.x : ks.y; k != k_end; k += sign) {
        int u = k * u_sample_spacing + u_sample_phase;
        ivec2 texel = texel_of(o, u, line_row(o, line, u));
        // Skip a run of sky in this tight loop rather than in the full step below.
        float z = fetch_z(texel);
        while (is_sky(z) && k + sign != k_end) {
            k += sign;
            u = k * u_sample_spacing + u_sample_phase;
            texel = texel_of(o, u, line_row(o, line, u));
            z = fetch_z(texel);
        }
        if (is_sky(z)) break;
        vec2 centre;
        z = line_sample(o, line, u, texel, centre);
        vec3 p = view_position(centre, z);
        vec3 e = toward_eye(p);
        // Stack maintenance: pop the top while the entry below dominates it for this receiver.
        Occluder best = Occluder(-1.0, 0.0, 0.0);
        if (count > 0) {
            best = occluder(stack[top], p, e);
            while (count > 1) {
                int below = (top + STACK_CAPACITY - 1) % STACK_CAPACITY;
                Occluder b = occluder(stack[below], p, e);
                if (!(b.elevation >= best.elevation && b.weight >= best.weight)) break;
                top = below;
                --count;
                best = b;
            }
        }
        if (in_output(texel)) {
#if ESTIMATOR == 0
            vec2 ab = vec2(1.0, 0.0);
            float tangent = FIXED_TANGENT;
#else
            vec2 ab = slice_normal(texel, centre, p, e, side);
            float np_len = length(ab);
            float tangent = -ab.y / np_len;
#endif
#if ESTIMATOR == 2
            float horizon = acos(clamp(tangent, -1.0, 1.0));   // angle from e; larger = lower
            float gamma = horizon - HALF_PI;
            float open_measure = slice_measure(horizon, gamma) - slice_measure(0.0, gamma);
#else
            float horizon = tangent;                            // elevation cosine
#endif
            float occlusion = 0.0;
#if OCCLUDERS == 1
            int walk = count;
#else
            int walk = min(count, 1);
#endif
            int entry = top;
            Occluder occ = best;
            for (int i = 0; i < walk; ++i) {
                if (i > 0) {
                    entry = (entry + STACK_CAPACITY - 1) % STACK_CAPACITY;
                    occ = occluder(stack[entry], p, e);
                }
                if (occ.dist == 0.0) continue;
                float f = falloff(occ.dist);
#if ESTIMATOR == 2
                float theta = acos(clamp(occ.elevation, -1.0, 1.0));
                if (theta < horizon) {
                    occlusion += f * (slice_measure(horizon, gamma) - slice_measure(theta, gamma));
                    horizon = theta;
                }
#else
                if (occ.elevation > horizon) {
                    occlusion += f * (occ.elevation - horizon);
                    horizon = occ.elevation;
                }
#endif
            }
            int idx = record_index(orientation, texel);
#if ESTIMATOR == 2
            vec2 record = np_len * vec2(occlusion, open_measure);   // both sides add up
            records[idx] = sign > 0 ? record : records[idx] + record;
#else
            float value = tangent + occlusion;                     // the paper's per-side value
            records[idx] = sign > 0 ? value : clamp(records[idx] + value, 0.0, 2.0) * 0.5;
#endif
        }
        // Push; a full ring overwrites its oldest entry (graceful overflow).
        top = (top + 1) % STACK_CAPACITY;
        stack[top] = p;
        count = min(count + 1, STACK_CAPACITY);
    }
}

void main() {
    int global_line = scrambled_group() * int(gl_WorkGroupSize.x) + int(gl_LocalInvocationID.x);
    if (global_line >= u_total_lines) return;
    int orientation = orientation_of_line(global_line);
    Orientation o = orientations[orientation];
    int line = global_line - o.extent.y;
    ivec2 ks = line_samples(o, line);
    if (ks.x > ks.y) return;
    sweep(o, orientation, line, ks, 1);
    sweep(o, orientation, line, ks, -1);
}
