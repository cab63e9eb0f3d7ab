// Pass 3 (gather): each output pixel interpolates, per orientation of its cell's direction set,
// the (occlusion, measure) records of the two nearest lines at the two nearest sample columns
// of its sub-image, weighted by distance and depth agreement. AO out: V = 1 - sum of occlusion / sum of measure over the orientations
// (the measure is 1 for the paper and horizon estimators: V = 1 - mean obscurance).
// BLOCK_MERGE 1 (Settings.block_merge, before an upsample): one invocation per 2 x 2 block of
// pixels, each pixel's V merged with the other sets of its block (no reconstruction stage).
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/lines.glsl"
#ifndef BLOCK_MERGE
#define BLOCK_MERGE 0
#endif

#if RECORD_CHUNKS
// A pixel's records are adjacent (lines.glsl) and fill whole 16-byte chunks: read them a chunk
// at a time (half the loads of cosine records, a quarter of the others').
layout(std430, binding = BINDING_RECORDS) readonly buffer Records { vec4 chunks[]; };
const int RECORD_FLOATS = RECORD_BYTES / 4;
#if RECORD_BYTES != 4 && RECORD_BYTES != 8
#error "chunks of cosine (8-byte) or obscurance (4-byte) records"
#endif
#else
layout(std430, binding = BINDING_RECORDS) readonly buffer Records { Record records[]; };
#endif
#if RECONSTRUCT || BLOCK_MERGE
// (outside the branches below: the library includes a file once)
#include "core/normals.glsl"
#endif
#if BLOCK_MERGE
#include "core/merge.glsl"
#endif
#if RECONSTRUCT
// Interleaved direction sets: reconstruct.comp merges each pixel with its neighbours' sets. It
// weighs each neighbour by its depth and normal: stored beside its V, (z, V, normal in
// octahedral coordinates) in one 16-byte texel, so that a neighbour costs one image load there
// rather than a depth, a normal and a V (on llvmpipe a storage buffer load per lane costs
// about 4x an image load). No normal (none given, a zero vector, sky): NO_OCTAHEDRAL.
#include "core/octahedral.glsl"
layout(rgba32f, binding = IMAGE_AUX) uniform writeonly image2D u_unmerged;
vec3 own_normal = vec3(0.0);
float own_z = 0.0;
void store(ivec2 pixel, float v) {
    imageStore(u_unmerged, pixel, vec4(own_z, v, own_normal == vec3(0.0) ? NO_OCTAHEDRAL : octahedral(own_normal)));
}
#if BENT_NORMALS
layout(std430, binding = BINDING_BENT_NORMALS) writeonly buffer UnmergedBent { vec4 unmerged_bent[]; };
void store_bent(ivec2 pixel, vec3 b) { unmerged_bent[pixel.y * u_output_size.x + pixel.x] = vec4(b, 0.0); }
#endif
#else
layout(r32f, binding = IMAGE_OUTPUT) uniform writeonly image2D u_visibility;
void store(ivec2 pixel, float v) { imageStore(u_visibility, pixel, vec4(v)); }
#if BLOCK_MERGE && BENT_NORMALS
#error "block merges carry V only (bent normals need full resolution)"
#endif
#if BENT_NORMALS
// xyz: the view-space unit bent normal (mean unoccluded direction), w: V. Sky: (0, 0, 1, 1).
layout(rgba16f, binding = IMAGE_BENT_NORMALS) uniform writeonly image2D u_bent_normals;
void store_bent(ivec2 pixel, vec3 b, float v) { imageStore(u_bent_normals, pixel, vec4(b, v)); }
#endif
#endif

// V of the pixel on input texel `texel` (view z `z`, not sky) from its own direction set's
// records; with bent normals also its unit bent normal.
float own_visibility(ivec2 texel, float z, out vec3 bent) {
#if BENT_NORMALS
    vec3 p = view_position_at(texel, z);
    vec3 e = toward_eye(p);
#endif
    bent = vec3(0.0);
    float obscurance = 0.0;
    float total_weight = 0.0;
#if RECORD_CHUNKS
    // As the loop below at unit spacing (each orientation's own record, weight 1), in its order.
    int first = record_index(0, texel) * RECORD_FLOATS / 4;
    for (int c = 0; c < RECORD_CHUNKS; ++c) {
        vec4 chunk = chunks[first + c];
#if RECORD_BYTES == 8
        obscurance += chunk.x;
        total_weight += chunk.y;
        obscurance += chunk.z;
        total_weight += chunk.w;
#else
        obscurance += chunk.x;
        obscurance += chunk.y;
        obscurance += chunk.z;
        obscurance += chunk.w;
        total_weight += 4.0;
#endif
    }
#else
    // The pixel's own direction set: that of its cell, swept over the cell's sub-image.
    ivec2 cell = texel % INTERLEAVE;
    ivec2 sub = texel / INTERLEAVE;
    int set_start = (cell.y * INTERLEAVE + cell.x) * u_set_size;
    // The orientations weigh the same (their directions are spaced evenly in angle).
    for (int slot = 0; slot < u_set_size; ++slot) {
#if BENT_NORMALS || !UNIT_SPACING
        // (unit spacing reads nothing of it but for bent normals: a load per slot and pixel
        // that llvmpipe cannot share between lanes, 40 % of the stage there)
        Orientation o = orientations[set_start + slot];
#endif
        vec2 sum = vec2(0.0);
        float weight = 0.0;
#if BENT_NORMALS
        vec2 moments = vec2(0.0);
#endif
#if UNIT_SPACING
        // Line and sample spacing 1: every texel of the sub-image is the receiver of exactly
        // one line of each orientation (tests/test_reference_match.py checks the layout), and
        // its own record is the interpolation's only tap of nonzero weight (1 along, 1 across,
        // 1 in depth): the general taps below reduce to it.
        Record r = records[record_index(slot, texel)];
#if BENT_NORMALS
        sum = r.xy;
        moments = r.zw;
#else
        sum = unpack_record(r);
#endif
        weight = 1.0;
#else
        ivec2 uv = o.layout_.x == 0 ? sub : sub.yx;
        float line_spacing = float(o.layout_.z) / float(FIX_ONE);
        int k0 = floor_div_near(uv.x - o.cell.z, u_sample_spacing);
        for (int dk = 0; dk < 2; ++dk) {
            int u = receiver_u(o, k0 + dk);
            float w_major = 1.0 - abs(float(u - uv.x)) / float(u_sample_spacing);
            if (w_major <= 0.0) continue;
            // Line whose unrounded position is at or just below this texel's centre.
            int below = floor_div_near(uv.y * FIX_ONE - o.layout_.y * u - o.layout_.w + FIX_ONE / 2,
                                       o.layout_.z);
            for (int dl = 0; dl < 2; ++dl) {
                int line = below + dl;
                if (line < 0 || line >= o.extent.x) continue;
                int row = line_row(o, line, u);
                float w_minor = 1.0 - abs(float(row - uv.y)) / line_spacing;
                if (w_minor <= 0.0) continue;
                ivec2 tap = texel_of(o, u, row);
                if (!in_output(tap)) continue;
                float tz = fetch_z(tap);
                if (is_sky(tz)) continue;
                float w_depth = 1.0 - abs(1.0 - tz / z) / u_depth_tolerance;
                if (w_depth <= 0.0) continue;
                float w = w_major * w_minor * w_depth;
#if BENT_NORMALS
                Record r = records[record_index(slot, tap)];
                sum += w * r.xy;
                moments += w * r.zw;
#else
                sum += w * unpack_record(records[record_index(slot, tap)]);
#endif
                weight += w;
            }
        }
#endif
        // An orientation with no agreeing tap says nothing about this pixel: leave it out.
        if (weight > 0.0) {
            obscurance += sum.x / weight;
            total_weight += sum.y / weight;
#if BENT_NORMALS
            // The forward sweep's side w at this pixel (the records hold its moment along it).
            // Slices are spaced evenly on screen, not in azimuth about e: off the image centre
            // their azimuthal density is dphi / dpsi = e.z / (1 - (t.e)^2), t the line's unit
            // direction in the view plane (1 at the centre and in orthographic views).
            vec3 w_side = slice_side(vec2(texel) + 0.5, p, e, -o.direction.xy);
            vec3 t = normalize(vec3(o.direction.xy / (vec2(u_input_size) * u_proj_scale), 0.0));
            float te = dot(t, e);
            float azimuth = e.z / max(1.0 - te * te, 1.0e-6);
            bent += azimuth * (moments.x * e + moments.y * w_side) / weight;
#endif
        }
    }
#endif
#if BENT_NORMALS
    float bl = length(bent);
    bent = bl > 0.0 ? bent / bl : e;     // every direction hidden: toward the eye
#endif
    return clamp(total_weight > 0.0 ? 1.0 - obscurance / total_weight : 1.0, 0.0, 1.0);
}

#if !BLOCK_MERGE
void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, u_output_size))) return;
    if (pixel.y < u_gather_rows.x || pixel.y >= u_gather_rows.y) return;    // another band's
    ivec2 texel = pixel + u_guard;
    float z = fetch_z(texel);
#if RECONSTRUCT
    own_normal = is_sky(z) ? vec3(0.0) : unit_normal(texel);
    own_z = z;
#endif
    if (is_sky(z)) {
        store(pixel, 1.0);
#if BENT_NORMALS && RECONSTRUCT
        store_bent(pixel, vec3(0.0, 0.0, 1.0));
#elif BENT_NORMALS
        store_bent(pixel, vec3(0.0, 0.0, 1.0), 1.0);
#endif
        return;
    }
    vec3 bent;
    float v = own_visibility(texel, z, bent);
    store(pixel, v);
#if BENT_NORMALS && RECONSTRUCT
    store_bent(pixel, bent);
#elif BENT_NORMALS
    store_bent(pixel, bent, v);
#endif
}
#else
// One invocation per 2 x 2 block of pixels (even rows and columns: its pixels hold the four
// sets, and the record bands hold whole blocks). q = 0..3: pixel (q % 2, q / 2) of the block.
vec3 block_positions[4];
vec3 block_normals[4];     // unit (0: none)
float block_values[4];
bool block_surface[4];      // in the output and not sky

// Pixel q's V merged with the block's others, each at BLOCK_MERGE_WEIGHT times the
// reconstruction's agreement (core/merge.glsl), a pixel alone on its surface as it does.
float merged_visibility(const int q) {
    vec3 p = block_positions[q], n = block_normals[q];
    float tolerance = MERGE_PLANE_TOLERANCE * length(p);
    vec2 merged = vec2(block_values[q], 1.0), continuous = merged;
    float beside = 0.0;
    for (int k = 0; k < 4; ++k) {
        if (k == q || !block_surface[k]) continue;
        float w = BLOCK_MERGE_WEIGHT * plane_agreement(block_positions[k] - p, n, tolerance);
#if NORMALS != 0
        continuous += w * vec2(block_values[k], 1.0);
        w *= normal_agreement(block_normals[k], n);
        beside += w;
#endif
        merged += w * vec2(block_values[k], 1.0);
    }
    float v = merged.x / merged.y;
#if NORMALS != 0
    v = mix(continuous.x / continuous.y, v, joined_share(beside));
#endif
    return v;
}

void main() {
    ivec2 first = ivec2(gl_GlobalInvocationID.xy) * 2;
    if (any(greaterThanEqual(first, u_output_size))) return;
    if (first.y < u_gather_rows.x || first.y >= u_gather_rows.y) return;    // another band's
    for (int q = 0; q < 4; ++q) {
        ivec2 pixel = first + ivec2(q % 2, q / 2);
        ivec2 texel = pixel + u_guard;
        float z = all(lessThan(pixel, u_output_size)) ? fetch_z(texel) : SKY_Z;
        block_surface[q] = !is_sky(z);
        block_positions[q] = view_position_at(texel, z);
        block_normals[q] = block_surface[q] ? unit_normal(texel) : vec3(0.0);
        vec3 bent;
        block_values[q] = block_surface[q] ? own_visibility(texel, z, bent) : 1.0;
    }
    for (int q = 0; q < 4; ++q) {
        ivec2 pixel = first + ivec2(q % 2, q / 2);
        if (all(lessThan(pixel, u_output_size))) store(pixel, block_surface[q] ? merged_visibility(q) : 1.0);
    }
}
#endif
