// Pass 2 (sweep): one invocation walks one line forward and then backward, keeping a bounded
// stack of occluders, and writes each receiver's obscurance for this orientation.
#version 430
layout(local_size_x = 64) in;
#include "common.glsl"

#if USE_NORMALS
layout(binding = 1) uniform sampler2D u_normals;
uniform int u_normals_unorm;   // 1: stored as n * 0.5 + 0.5
#endif
layout(std430, binding = 0) buffer Records { float records[]; };
uniform int u_total_lines;

// The paper's fixed tangent: the evaluation tangent without normals, and always the pop
// criterion, so that stack maintenance never depends on a receiver's normal.
const float FIXED_TANGENT = -0.85;

struct Occluder { float elevation; float weight; };

Occluder occluder(vec3 o, vec3 p, vec3 e) {
    vec3 v = o - p;
    float dist = length(v);
    // A coincident point has no direction: it neither occludes nor dominates.
    if (!(dist > 1.0e-7 * (1.0 + length(p)))) return Occluder(-1.0, 0.0);
    float c = dot(v, e) / dist;
    return Occluder(c, max(0.0, c - FIXED_TANGENT) * falloff(dist));
}

float receiver_tangent(ivec2 texel, vec2 centre, vec3 p, vec3 e, vec2 side) {
#if USE_NORMALS
    vec3 n = texelFetch(u_normals, texel, 0).xyz;
    if (u_normals_unorm == 1) n = n * 2.0 - 1.0;
    // Direction in the slice, perpendicular to e, toward the side the occluders come from.
    vec3 q = view_position(centre + side, p.z) - p;
    vec3 d = q - e * dot(q, e);
    float dl = length(d);
    float nl = length(n);
    if (!(dl > 0.0) || !(nl > 0.0)) return FIXED_TANGENT;
    d /= dl;
    float a = max(dot(n, e) / nl, 1.0e-3);   // a normal facing away is treated as edge-on
    float b = dot(n, d) / nl;
    float len = length(vec2(a, b));
    return -b / len;
#else
    return FIXED_TANGENT;
#endif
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
        Occluder best = Occluder(-1.0, 0.0);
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
            float tangent = receiver_tangent(texel, centre, p, e, side);
            float value = tangent;
            if (count > 0)
                value += max(0.0, best.elevation - tangent) * falloff(length(stack[top] - p));
            int idx = record_index(orientation, texel);
            records[idx] = sign > 0 ? value : clamp(records[idx] + value, 0.0, 2.0) * 0.5;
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
