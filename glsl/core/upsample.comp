// Reduced resolution, out: each output pixel takes V from the 4 x 4 reduced texels around it,
// weighted by a tent two reduced texels wide on either side times surface agreement, so that V
// crosses neither
// a depth discontinuity nor a crease: a tap counts only where the pixel lies on the tap's
// tangent plane (within MERGE_PLANE_TOLERANCE of the pixel's view distance) and faces the same
// way (the reconstruction's normal ramp); without normals, where its depth agrees within the
// same tolerance. The tent is wider than a bilinear one so that a scene moving by a pixel does not
// flicker at the reduced grid's period (docs/stability.md at half resolution: bilinear taps
// flickered 1.2x as much as the full-resolution pass, this tent no more than it), and so that a
// pixel beside a silhouette finds taps of its own surface beyond the blocks that kept the near
// one (with 2 x 2 taps at a quarter resolution, floor pixels beside a box took the box's V).
//
// Each tap is two image loads: a workgroup sharing its footprint through shared memory would
// make it a fraction of one, but llvmpipe runs a barrier as a switch between every invocation's
// coroutine (7x the stage's time here).
//
// NORMALS    0 none, 1 the app's normal texture, 2 the buffer of normals from depth
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"

#include "core/normals.glsl"
// Each reduced texel's tangent plane (n, -n.q) (downsample.comp); sky: no point near.
layout(rgba32f, binding = IMAGE_AUX2) uniform readonly image2D u_low_planes;
layout(r32f, binding = IMAGE_AUX) uniform readonly image2D u_low_visibility;
layout(r32f, binding = IMAGE_OUTPUT) uniform writeonly image2D u_visibility;
uniform ivec2 u_low_output_size;
uniform int u_low_guard;


// How far a tap is from the pixel's surface (p, n): (p's distance from the tap's tangent plane
// in units of `tolerance`, 1 - the cosine between their normals). Without normals the planes
// are z = const: the depth difference.
vec2 mismatch(vec4 plane, vec3 p, vec3 n, float tolerance) {
#if NORMALS
    return vec2(abs(dot(plane.xyz, p) + plane.w) / tolerance, 1.0 - dot(plane.xyz, n));
#else
    return vec2(abs(p.z + plane.w) / tolerance, 0.0);
#endif
}

// 1 on the pixel's surface, falling to 0 off it (the reconstruction's plane and normal ramps).
float agreement(vec2 m) {
    return max(0.0, 1.0 - m.x) * smoothstep(MERGE_NORMAL_LO, MERGE_NORMAL_HI, 1.0 - m.y);
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, u_output_size))) return;
    ivec2 texel = pixel + u_guard;
    float z = fetch_z(texel);
    if (is_sky(z)) {
        imageStore(u_visibility, pixel, vec4(1.0));
        return;
    }
    vec3 p = view_position_at(texel, z);
    vec3 n = unit_normal(texel);
    float tolerance = MERGE_PLANE_TOLERANCE * length(p);
    // the pixel's centre in reduced texel coordinates (centres at integers)
    vec2 c = (vec2(texel) + 0.5) / float(REDUCTION) - 0.5;
    ivec2 base = ivec2(floor(c));
    vec2 f = c - vec2(base);
    // taps past the reduced output repeat its edge (sky taps weigh 0 through their plane)
    ivec2 lo = ivec2(u_low_guard), hi = lo + u_low_output_size - 1;
    // A pixel that no tap agrees with (the far side of a silhouette whose blocks kept the near
    // surface, a face narrower than a block) takes the least mismatched of them: the FALLBACK
    // term, far below any agreeing tap's weight, decides only then.
    float sum = 0.0, weight = 0.0;
    for (int dy = 1 - UPSAMPLE_REACH; dy <= UPSAMPLE_REACH; ++dy) {
        for (int dx = 1 - UPSAMPLE_REACH; dx <= UPSAMPLE_REACH; ++dx) {
            ivec2 low = clamp(base + ivec2(dx, dy), lo, hi);
            vec2 m = mismatch(imageLoad(u_low_planes, low), p, n, tolerance);
            vec2 tent = max(vec2(0.0), 1.0 - abs(vec2(dx, dy) - f) / float(UPSAMPLE_REACH));
            float w = tent.x * tent.y * (agreement(m) + UPSAMPLE_FALLBACK / (1.0 + m.x + m.y / (1.0 - MERGE_NORMAL_HI)));
            sum += w * imageLoad(u_low_visibility, low - u_low_guard).r;
            weight += w;
        }
    }
    float v = weight > 0.0 ? sum / weight : 1.0;     // 0: every tap sky, or past the fallback's range
    imageStore(u_visibility, pixel, vec4(v));
}
