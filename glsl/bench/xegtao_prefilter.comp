// XeGTAO pass 1: view depth (from the app's depth, linearized here, as shipped; or a reduced
// pass's view z) and its 4 filtered MIPs, one 16x16 block per work group. Each
// coarser texel averages the four below it, weighted down where they lie well in front of
// the farthest of them (so thin foreground does not bleed into the MIPs as a solid).
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"
#include "bench/xegtao.glsl"

layout(r32f, binding = IMAGE_OUTPUT) uniform writeonly image2D u_mip0;
layout(r32f, binding = IMAGE_AUX) uniform writeonly image2D u_mip1;
layout(r32f, binding = IMAGE_AUX2) uniform writeonly image2D u_mip2;
layout(r32f, binding = IMAGE_AUX3) uniform writeonly image2D u_mip3;
layout(r32f, binding = IMAGE_AUX4) uniform writeonly image2D u_mip4;

shared float scratch[8][8];

float depth_of(float z) { return is_sky(z) ? XE_SKY_DEPTH : -z; }

float mip_filter(float d0, float d1, float d2, float d3) {
    float far_ = max(max(d0, d1), max(d2, d3));
    // The authors' empirical 0.75: MIPs use a slightly shorter ramp than the main pass.
    vec2 ramp = xe_falloff_ramp(0.75 * u_radius * XE_RADIUS_MULTIPLIER);
    vec4 w = clamp((far_ - vec4(d0, d1, d2, d3)) * ramp.x + ramp.y, 0.0, 1.0);
    return dot(w, vec4(d0, d1, d2, d3)) / (w.x + w.y + w.z + w.w);
}

void main() {
    ivec2 local = ivec2(gl_LocalInvocationID.xy);
    ivec2 base = ivec2(gl_WorkGroupID.xy) * 8 + local;
    ivec2 t = base * 2;
    vec4 z = fetch_z_2x2(t);      // one gather of the raw depth where this stage linearizes it, as shipped
    float d0 = depth_of(z.x), d1 = depth_of(z.y), d2 = depth_of(z.z), d3 = depth_of(z.w);
    imageStore(u_mip0, t, vec4(d0));
    imageStore(u_mip0, t + ivec2(1, 0), vec4(d1));
    imageStore(u_mip0, t + ivec2(0, 1), vec4(d2));
    imageStore(u_mip0, t + ivec2(1, 1), vec4(d3));
    float m = mip_filter(d0, d1, d2, d3);
    imageStore(u_mip1, base, vec4(m));
    scratch[local.x][local.y] = m;
    for (int level = 2; level < XE_DEPTH_MIPS; ++level) {
        barrier();
        int step_ = 1 << (level - 2);           // scratch spacing of the level below
        bool writes = all(equal(local % (2 * step_), ivec2(0)));
        if (writes) {
            m = mip_filter(scratch[local.x][local.y], scratch[local.x + step_][local.y],
                           scratch[local.x][local.y + step_], scratch[local.x + step_][local.y + step_]);
        }
        barrier();
        if (writes) {
            scratch[local.x][local.y] = m;
            ivec2 at = base >> (level - 1);
            if (level == 2) imageStore(u_mip2, at, vec4(m));
            else if (level == 3) imageStore(u_mip3, at, vec4(m));
            else imageStore(u_mip4, at, vec4(m));
        }
    }
}
