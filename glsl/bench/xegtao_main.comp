// XeGTAO pass 2: per pixel, SLICES slices x STEPS steps per side (the preset), rotated and
// jittered by a Hilbert-curve-indexed R2 sequence; horizons found on the depth MIPs, samples
// faded toward the slice's low horizon over the falloff ramp; the analytic cosine-weighted
// slice integral with the projected normal, raised to the final power. Also writes the
// depth edges the denoise pass uses. Sky gets 1 and no edges.
#version 430
layout(local_size_x = 8, local_size_y = 8) in;
#include "core/view.glsl"
#include "bench/screen_space.glsl"
#include "bench/xegtao.glsl"

layout(binding = UNIT_AUX) uniform sampler2D u_depth_mips;    // nearest, MIP nearest, clamp to edge
layout(r32f, binding = IMAGE_OUTPUT) uniform writeonly image2D u_ao_term;
layout(r32f, binding = IMAGE_AUX) uniform writeonly image2D u_edges;

const float PI = 3.14159265358979;
const float HALF_PI = 1.57079632679490;

// 16-bit Hilbert index of (x, y) in a 64 x 64 tile: neighbouring pixels get neighbouring
// indices, so the R2 sequence below spreads them evenly (blue-noise-like).
uint hilbert_index(uvec2 p) {
    uint index = 0u;
    for (uint level = 32u; level > 0u; level >>= 1u) {
        uint rx = (p.x & level) > 0u ? 1u : 0u;
        uint ry = (p.y & level) > 0u ? 1u : 0u;
        index += level * level * ((3u * rx) ^ ry);
        if (ry == 0u) {
            if (rx == 1u) p = uvec2(63u) - p;
            p = p.yx;
        }
    }
    return index;
}

vec2 spatial_noise(ivec2 pixel) {
    uint index = hilbert_index(uvec2(pixel) % 64u);
    return fract(0.5 + float(index) * vec2(0.75487766624669276, 0.56984029099805326));
}

float depth_at(vec2 texel_centre, float mip) {
    return textureLod(u_depth_mips, texel_centre / vec2(u_input_size), mip).r;
}

// Edges to the left, right, top and bottom neighbours: 1 = same surface (the depth step, or
// its slope-corrected version, is under ~1 % of the depth), 0 = a discontinuity.
vec4 depth_edges(float c, float l, float r, float t, float b) {
    vec4 d = vec4(l, r, t, b) - c;
    float slope_lr = 0.5 * (d.y - d.x), slope_tb = 0.5 * (d.w - d.z);
    vec4 adjusted = d + vec4(slope_lr, -slope_lr, slope_tb, -slope_tb);
    return clamp(1.25 - min(abs(d), abs(adjusted)) / (c * 0.011), 0.0, 1.0);
}

// 2 bits per edge, as XeGTAO packs them (0, 1/3, 2/3, 1 survive the round trip).
float pack_edges(vec4 e) {
    vec4 q = floor(clamp(e, 0.0, 1.0) * 2.9 + 0.5);
    return dot(q, vec4(64.0, 16.0, 4.0, 1.0)) / 255.0;
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, u_output_size))) return;
    ivec2 texel = pixel + u_guard;
    vec2 centre = vec2(texel) + 0.5;
    // As shipped, the texel and its four neighbours in two gathers of MIP 0 (at the corners below
    // left and above right of the texel): (-1, 0) (0, 0) (0, -1) (-1, -1) and (0, 1) (1, 1) (1, 0) (0, 0).
    vec4 below_left = textureGather(u_depth_mips, vec2(texel) / vec2(u_input_size));
    vec4 above_right = textureGather(u_depth_mips, vec2(texel + 1) / vec2(u_input_size));
    float depth = below_left.y;
    if (!(depth < 0.5 * XE_SKY_DEPTH)) {
        imageStore(u_ao_term, pixel, vec4(1.0 / XE_TERM_SCALE));
        imageStore(u_edges, pixel, vec4(0.0));
        return;
    }
    // texel rows run upward (GL): "top" is the row above
    float dl = below_left.x, dr = above_right.z, dt = above_right.x, db = below_left.z;
    imageStore(u_edges, pixel, vec4(pack_edges(depth_edges(depth, dl, dr, dt, db))));

    vec3 n = receiver_normal(texel);
    depth *= 0.99999;    // nudged toward the eye against depth precision (fp32 depths)
    vec3 p = view_position(centre, -depth);
    vec3 view_vec = normalize(-p);

    float effect_radius = u_radius * XE_RADIUS_MULTIPLIER;
    vec2 ramp = xe_falloff_ramp(effect_radius);
    float screen_radius = effect_radius * texels_per_unit(p);
    float visibility = clamp((10.0 - screen_radius) / 100.0, 0.0, 1.0) * 0.5;   // fades tiny radii out
    const float TOO_CLOSE = 1.3;         // texels: never sample the centre pixel
    float min_s = TOO_CLOSE / screen_radius;
    vec2 noise = spatial_noise(pixel);

    for (int slice = 0; slice < SLICES; ++slice) {
        float phi = (float(slice) + noise.x) / float(SLICES) * PI;
        vec2 omega = vec2(cos(phi), sin(phi));
        vec3 dir = vec3(omega, 0.0);
        vec3 ortho_dir = dir - dot(dir, view_vec) * view_vec;
        vec3 axis = normalize(cross(ortho_dir, view_vec));
        vec3 proj_n = n - axis * dot(n, axis);
        float sign_n = sign(dot(ortho_dir, proj_n));
        float proj_len = length(proj_n);
        float cos_n = clamp(dot(proj_n, view_vec) / proj_len, 0.0, 1.0);
        float gamma = sign_n * acos(cos_n);
        float low0 = cos(gamma + HALF_PI), low1 = cos(gamma - HALF_PI);
        float horizon0 = low0, horizon1 = low1;     // +omega side, -omega side
        for (int step_ = 0; step_ < STEPS; ++step_) {
            // R1 sequence per step, decorrelated from the slice's
            float step_noise = fract(noise.y + float(slice + step_ * STEPS) * 0.6180339887498948);
            float s = (float(step_) + step_noise) / float(STEPS);
            s = pow(s, XE_SAMPLE_DISTRIBUTION_POWER) + min_s;
            vec2 offset = s * screen_radius * omega;
            float mip = clamp(log2(length(offset)) - XE_DEPTH_MIP_OFFSET, 0.0, float(XE_DEPTH_MIPS));
            offset = round(offset);               // at texel centres: the slope stays right
            vec2 t0 = centre + offset, t1 = centre - offset;
            vec3 delta0 = view_position(t0, -depth_at(t0, mip)) - p;
            vec3 delta1 = view_position(t1, -depth_at(t1, mip)) - p;
            float dist0 = length(delta0), dist1 = length(delta1);
            float w0 = clamp(dist0 * ramp.x + ramp.y, 0.0, 1.0);
            float w1 = clamp(dist1 * ramp.x + ramp.y, 0.0, 1.0);
            float c0 = mix(low0, dot(delta0 / dist0, view_vec), w0);
            float c1 = mix(low1, dot(delta1 / dist1, view_vec), w1);
            horizon0 = max(horizon0, c0);
            horizon1 = max(horizon1, c1);
        }
        // the authors' fudge against slight over-darkening on steep slopes
        proj_len = mix(proj_len, 1.0, 0.05);
        float h0 = -acos(clamp(horizon1, -1.0, 1.0));
        float h1 = acos(clamp(horizon0, -1.0, 1.0));
        float arc0 = (cos_n + 2.0 * h0 * sin(gamma) - cos(2.0 * h0 - gamma)) * 0.25;
        float arc1 = (cos_n + 2.0 * h1 * sin(gamma) - cos(2.0 * h1 - gamma)) * 0.25;
        visibility += proj_len * (arc0 + arc1);
    }
    visibility /= float(SLICES);
    visibility = max(0.03, pow(visibility, XE_FINAL_VALUE_POWER));
    imageStore(u_ao_term, pixel, vec4(xe_unorm8(visibility / XE_TERM_SCALE)));
}
