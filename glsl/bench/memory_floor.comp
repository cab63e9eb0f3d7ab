// Benchmark only: the sweep's memory traffic without its stack logic. Same lines, same depth
// reads, same record writes (forward, then read-modify-write backward): the floor the real
// sweep is measured against.
#version 430
layout(local_size_x = 64) in;
#include "core/lines.glsl"

layout(std430, binding = BINDING_RECORDS) buffer Records { float records[]; };

void walk(Orientation o, int orientation, int line, ivec2 ks, int sign) {
    int k_end = sign > 0 ? ks.y + 1 : ks.x - 1;
    for (int k = sign > 0 ? ks.x : ks.y; k != k_end; k += sign) {
        int u = receiver_u(o, k);
        ivec2 texel = texel_of(o, u, line_row(o, line, u));
        float texel_z = fetch_z(texel);
        if (is_sky(texel_z) || !in_output(texel)) continue;
        vec2 centre;
        int axis = o.layout_.x;
        float z = line_sample(axis, texel, line_position(o, line, INTERLEAVE * u), texel_z, centre);
        float value = view_position(centre, z).x;
        int idx = record_index(o.cell.w, texel);
        records[idx] = sign > 0 ? value : records[idx] + value;
    }
}

void main() {
    int group = scrambled_group();
    if (group < 0) return;
    int global_line = group * int(gl_WorkGroupSize.x) + int(gl_LocalInvocationID.x);
    if (global_line >= u_total_lines) return;
    int orientation = orientation_of_line(global_line);
    Orientation o = orientations[orientation];
    int line = global_line - o.extent.y;
    ivec2 ks = line_samples(o, line);
    if (ks.x > ks.y) return;
    walk(o, orientation, line, ks, 1);
    walk(o, orientation, line, ks, -1);
}
