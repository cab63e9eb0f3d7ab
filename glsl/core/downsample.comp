// Reduced resolution, in: each REDUCTION x REDUCTION block of input texels becomes one texel of
// the reduced pass's input, with that texel's own normal: the block's nearest surface (the
// largest view z that is not sky), and in every other block of a checkerboard its farthest
// surface within the depth tolerance of the nearest. Where a block holds two such surfaces (a
// crease, a step: the treads between the risers of stairs seen at a grazing angle, a pole just
// in front of a wall) both stay in the reduced image, so that the upsample finds taps on each.
// Across a silhouette (a gap beyond the tolerance) the near surface keeps every block: a far one
// there would put a checkerboard into the silhouette that the reduced sweep walks along its
// lines (dark smudges on the near side). An average would lie on no surface.
// The reduced texel lies at its block's centre (lsao_gl.reduced adjusts the projection), so its
// depth is the chosen surface's there: where the centre's view ray meets the chosen texel's
// tangent plane. The chosen texel's own depth, half an input texel away, would float the
// reduced surface in front of the real one on every plane seen at a grazing angle, and lighten
// every crease.
//
// NORMALS    0 none, 1 the app's normal texture, 2 the buffer of normals from depth
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"

// Depth across a block is averaged in the quantity affine in screen space across a plane.
float affine_depth(float z) { return u_proj_w.x == 0.0 ? z : 1.0 / z; }
float from_affine(float a) { return u_proj_w.x == 0.0 ? a : 1.0 / a; }

#if NORMALS == 1
layout(binding = UNIT_INPUT) uniform sampler2D u_normals;
uniform int u_normals_unorm;   // 1: stored as n * 0.5 + 0.5
#elif NORMALS == 2
layout(std430, binding = BINDING_NORMALS) readonly buffer Normals { vec4 normals[]; };
#endif
layout(std430, binding = BINDING_LOW_Z) writeonly buffer LowZ { float low_z[]; };
#if NORMALS
layout(std430, binding = BINDING_LOW_NORMALS) writeonly buffer LowNormals { vec4 low_normals[]; };
#endif
// Per reduced texel, its tangent plane (n, -n.q) for the upsample's tests: one load there.
// Without normals the plane z = q.z; sky a plane no point lies near.
layout(std430, binding = BINDING_LOW_PLANES) writeonly buffer LowPlanes { vec4 low_planes[]; };
uniform ivec2 u_low_input_size;

void main() {
    ivec2 low = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(low, u_low_input_size))) return;
    ivec2 first = low * REDUCTION;
    ivec2 last = min(first + REDUCTION, u_input_size) - 1;   // blocks may reach past the input
    float z = SKY_Z;
    ivec2 chosen = first;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            float zi = fetch_z(ivec2(x, y));
            if (!is_sky(zi) && (is_sky(z) || zi > z)) {
                z = zi;
                chosen = ivec2(x, y);
            }
        }
    }
    if (((low.x + low.y) & 1) == 1 && !is_sky(z)) {
        float near_z = z;
        for (int y = first.y; y <= last.y; ++y) {
            for (int x = first.x; x <= last.x; ++x) {
                float zi = fetch_z(ivec2(x, y));
                if (!is_sky(zi) && zi < z && abs(1.0 - zi / near_z) < u_depth_tolerance) {
                    z = zi;
                    chosen = ivec2(x, y);
                }
            }
        }
    }
    int index = low.y * u_low_input_size.x + low.x;
    if (is_sky(z)) {
        low_z[index] = z;
#if NORMALS
        low_normals[index] = vec4(0.0, 0.0, 1.0, 0.0);
#endif
        low_planes[index] = vec4(0.0, 0.0, 0.0, SKY_Z);
        return;
    }
    vec2 centre = vec2(first) + 0.5 * float(REDUCTION);
    // The depths of the block's texels on the chosen surface bound its depth at the centre (a
    // surface that spans the block interpolates them): no extrapolation along a plane seen
    // edge-on, at a silhouette, floats the reduced texel off the surface.
    float z_lo = z, z_hi = z;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            float zi = fetch_z(ivec2(x, y));
            if (!is_sky(zi) && abs(1.0 - zi / z) < u_depth_tolerance) {
                z_lo = min(z_lo, zi);
                z_hi = max(z_hi, zi);
            }
        }
    }
#if NORMALS
#if NORMALS == 1
    vec3 n = texelFetch(u_normals, chosen, 0).xyz;
    n = u_normals_unorm == 1 ? n * 2.0 - 1.0 : n;
    float len = length(n);
    n = len > 0.0 ? n / len : vec3(0.0);
#else
    vec3 n = normals[chosen.y * u_input_size.x + chosen.x].xyz;
#endif
    // view_position(centre, t) = a + t b (affine in t for both kinds of projection)
    vec3 a = view_position(centre, 0.0), b = view_position(centre, 1.0) - a;
    float facing = dot(b, n);
    float zc = abs(facing) > 1.0e-6 ? dot(view_position_at(chosen, z) - a, n) / facing : z;
    zc = clamp(zc, z_lo, z_hi);
    low_z[index] = zc;
    low_normals[index] = vec4(n, 0.0);
    low_planes[index] = vec4(n, -dot(n, view_position(centre, zc)));
#else
    // without normals: the mean affine depth of the block's texels on that surface (exact on a
    // plane whose texels fill the block)
    float sum = 0.0;
    int count = 0;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            float zi = fetch_z(ivec2(x, y));
            if (!is_sky(zi) && abs(1.0 - zi / z) < u_depth_tolerance) {
                sum += affine_depth(zi);
                ++count;
            }
        }
    }
    float zc = count == REDUCTION * REDUCTION ? from_affine(sum / float(count)) : z;
    low_z[index] = zc;
    low_planes[index] = vec4(0.0, 0.0, 1.0, -zc);
#endif
}
