// Reduced resolution, in: each REDUCTION x REDUCTION block of input texels becomes one texel of
// the reduced pass's input, with that texel's own normal: the block's nearest surface (the
// largest view z that is not sky), and in every other block of a checkerboard its farthest
// surface within the depth tolerance of the nearest. Where a block holds two such surfaces (a
// crease, a step: the treads between the risers of stairs seen at a grazing angle, a pole just
// in front of a wall) both stay in the reduced image, so that the upsample finds taps on each,
// wherever the block's centre lies on the far one.
// Across a silhouette (a gap beyond the tolerance) the near surface keeps every block: a far one
// there would put a checkerboard into the silhouette that the reduced sweep walks along its
// lines (dark smudges on the near side). An average would lie on no surface.
// The reduced texel lies at its block's centre (lsao_gl.reduced adjusts the projection), so its
// depth is the chosen surface's there: where the centre's view ray meets the chosen texel's
// tangent plane. The chosen texel's own depth, half an input texel away, would float the
// reduced surface in front of the real one on every plane seen at a grazing angle, and lighten
// every crease. Its tangent plane, for the upsample, is the chosen texel's normal through that
// point.
//
// NORMALS    0 none, 1 the app's normal texture, 2 the buffer of normals from depth
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"

#include "core/normals.glsl"
#include "core/planes.glsl"
layout(r32f, binding = IMAGE_AUX) uniform writeonly image2D u_low_z;     // the reduced pass's view z
#if NORMALS
layout(rgba32f, binding = IMAGE_AUX3) uniform writeonly image2D u_low_normals;   // the reduced pass reads a texture
#endif
// Per reduced texel its tangent plane for the upsample's tests (core/planes.glsl): one load there.
layout(rg32ui, binding = IMAGE_AUX2) uniform writeonly uimage2D u_low_planes;
uniform ivec2 u_low_input_size;
const uvec4 SKY_PLANE = uvec4(floatBitsToUint(SKY_Z), 0u, 0u, 0u);

const int BLOCK = REDUCTION * REDUCTION;
#if NORMALS
// The chosen texel's tangent plane at the block's centre: its unit normal `n`, the view z `zc`
// where the centre's ray meets it, and the range z_lo..z_hi of the block's texels on it.
// view_position(centre, t) = a + t b (affine in t for both kinds of projection). The depths of
// the block's texels on that plane bound it (a surface that spans the block interpolates them),
// to the tolerance. False where the ray meets the plane beyond the block's farthest texel on it,
// or before its nearest, by more than half their range (or not at all): the centre lies past
// the surface's edge (a floor receding to its horizon or cut by the near plane, a curved
// surface's silhouette, an edge-on face), as a line's sample past a receding plane's horizon
// does (lines.glsl line_sample).
bool plane_at_centre(ivec2 first, vec2 centre, float zs[BLOCK], int chosen, float z_chosen, out vec3 n,
                     out float z_lo, out float z_hi, out float zc) {
    ivec2 texel = first + ivec2(chosen % REDUCTION, chosen / REDUCTION);
    n = unit_normal(texel);
    vec3 q = view_position_at(texel, z_chosen);
    z_lo = z_chosen;
    z_hi = z_chosen;
    for (int i = 0; i < BLOCK; ++i) {
        if (is_sky(zs[i])) continue;
        vec3 qi = view_position_at(first + ivec2(i % REDUCTION, i / REDUCTION), zs[i]);
        if (abs(dot(qi - q, n)) <= MERGE_PLANE_TOLERANCE * length(qi)) {
            z_lo = min(z_lo, zs[i]);
            z_hi = max(z_hi, zs[i]);
        }
    }
    vec3 a = view_position(centre, 0.0), b = view_position(centre, 1.0) - a;
    float facing = dot(b, n);
    zc = abs(facing) > 1.0e-6 ? dot(q - a, n) / facing : SKY_Z;
    float margin = 0.5 * (z_hi - z_lo) - EDGE_MARGIN * z_lo;
    return zc < 0.0 && zc >= z_lo - margin && zc <= z_hi + margin;
}
#endif

void main() {
    ivec2 low = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(low, u_low_input_size))) return;
    ivec2 first = low * REDUCTION;
    // the block's view z, read once (sky past the input's edges: blocks may reach past it)
    // (zs is indexed by loop counters only, which the compiler unrolls: the chosen texels are
    // kept as an index and a depth, so that the array stays in registers; an array indexed at
    // run time is a gather and a scatter per access on a CPU renderer)
    float zs[BLOCK];
    for (int q = 0; q < BLOCK / 4; ++q) {      // in 2 x 2 quads
        ivec2 corner = 2 * ivec2(q % (REDUCTION / 2), q / (REDUCTION / 2));
        vec4 quad = fetch_z_2x2(first + corner);
        for (int k = 0; k < 4; ++k) {
            ivec2 at = corner + ivec2(k % 2, k / 2);
            zs[at.y * REDUCTION + at.x] = all(lessThan(first + at, u_input_size)) ? quad[k] : SKY_Z;
        }
    }
    int nearest = 0;
    float z = SKY_Z;       // zs[nearest]
    for (int i = 0; i < BLOCK; ++i) {
        if (i == 0 || (!is_sky(zs[i]) && (is_sky(z) || zs[i] > z))) {
            nearest = i;
            z = zs[i];
        }
    }
    if (is_sky(z)) {
        imageStore(u_low_z, low, vec4(z));
#if NORMALS
        imageStore(u_low_normals, low, vec4(0.0, 0.0, 1.0, 0.0));
#endif
        imageStore(u_low_planes, low, SKY_PLANE);
        return;
    }
    // Every other block: the farthest texel on the nearest one's surface (within the depth
    // tolerance). Without normals, the mean affine depth of the block's texels on that surface is
    // the surface's depth at the centre on a plane whose texels fill the block.
    bool far_side = ((low.x + low.y) & 1) == 1;
    int chosen = nearest;
    float z_chosen = z;
    float affine_sum = 0.0;
    int on_surface = 0;
    for (int i = 0; i < BLOCK; ++i) {
        if (is_sky(zs[i]) || !(abs(1.0 - zs[i] / z) < u_depth_tolerance)) continue;
        if (far_side && zs[i] < z_chosen) {
            chosen = i;
            z_chosen = zs[i];
        }
        affine_sum += affine_depth(zs[i]);
        ++on_surface;
    }
    vec2 centre = vec2(first) + 0.5 * float(REDUCTION);
#if NORMALS
    float z_lo, z_hi, zc;
    vec3 n;
    bool meets = plane_at_centre(first, centre, zs, chosen, z_chosen, n, z_lo, z_hi, zc);
    // A far-side texel whose plane the centre's ray misses (an edge-on face, a stair's riser
    // seen from above) would put a point off its face, inside the solid behind it, into the
    // reduced image, which the reduced sweep darkens: the block keeps its nearest surface.
    if (chosen != nearest && !meets) {
        chosen = nearest;
        meets = plane_at_centre(first, centre, zs, nearest, z, n, z_lo, z_hi, zc);
    }
    // Only a block the surface covers in part can have its centre past the surface's edge: a
    // covered one keeps its texel whatever its normal says (an app's normal-mapped normals).
    bool covered = on_surface == BLOCK;
    if (!covered && !meets) {
        imageStore(u_low_z, low, vec4(SKY_Z));
        imageStore(u_low_normals, low, vec4(0.0, 0.0, 1.0, 0.0));
        imageStore(u_low_planes, low, SKY_PLANE);
        return;
    }
    zc = clamp(zc, z_lo, z_hi);
    imageStore(u_low_z, low, vec4(zc));
    imageStore(u_low_normals, low, vec4(n, 0.0));
    uint bits = encode_normal(n);
    float w = -dot(decode_normal(bits), view_position(centre, zc));
    imageStore(u_low_planes, low, uvec4(floatBitsToUint(w), bits, 0u, 0u));
#else
    float zc = on_surface == BLOCK ? from_affine(affine_sum / float(BLOCK)) : z_chosen;
    imageStore(u_low_z, low, vec4(zc));
    imageStore(u_low_planes, low, uvec4(floatBitsToUint(-zc), 0u, 0u, 0u));
#endif
}
