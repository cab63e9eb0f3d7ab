// Pass 1 (depth in): window-space or linear depth -> view-space z, sky marked as SKY_Z.
// Every later pass reads this one float per texel instead of redoing the projection maths.
// SAMPLES  0: a single-sampled input; n > 1: a multisampled one, resolved to the nearest of its
//          n samples (the largest view z that is not sky): a pixel keeps one real surface, the
//          one in front, instead of an average that lies on none (a floating ridge at every
//          silhouette), and a silhouette's occluder keeps its pixels.
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#define VIEW_Z_WRITER
#include "core/view.glsl"

#if SAMPLES
layout(binding = UNIT_INPUT) uniform sampler2DMS u_depth;
#else
layout(binding = UNIT_INPUT) uniform sampler2D u_depth;
#endif

float view_z_of(float d) {
#if LINEAR_DEPTH
    // Distance along the view axis; anything not positive and finite is sky.
    if (!(d > 0.0 && d < SKY_LIMIT)) return SKY_Z;
    return -d;
#else
    if (!(d >= 0.0 && d <= 1.0) || d == u_far_depth) return SKY_Z;
    float ndc = 2.0 * d - 1.0;
    float den = ndc * u_proj_w.x - u_proj_z.x;
    float z = (u_proj_z.y - ndc * u_proj_w.y) / den;
    float w = u_proj_w.x * z + u_proj_w.y;
    if (!(abs(z) < SKY_LIMIT) || !(w > 0.0)) return SKY_Z;   // at infinity or behind the eye
    return z;
#endif
}

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, u_input_size))) return;
#if SAMPLES
    float z = SKY_Z;
    for (int i = 0; i < SAMPLES; ++i) {
        float zi = view_z_of(texelFetch(u_depth, texel, i).r);
        if (zi != SKY_Z && (z == SKY_Z || zi > z)) z = zi;
    }
    imageStore(u_view_z, texel, vec4(z));
#else
    float d = texelFetch(u_depth, texel, 0).r;
    imageStore(u_view_z, texel, vec4(view_z_of(d)));
#endif
}
