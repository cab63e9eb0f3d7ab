// Pass 1 (depth in): window-space or linear depth -> view-space z, sky marked as SKY_Z
// (core/view.glsl depth_view_z). Every later pass reads this one float per texel instead of
// redoing the projection maths.
// SAMPLES  0: a single-sampled input; n > 1: a multisampled one, resolved to the nearest of its
//          n samples.
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#define VIEW_Z_WRITER
#include "core/view.glsl"

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, u_input_size))) return;
    imageStore(u_view_z, texel, vec4(depth_view_z(texel)));
}
