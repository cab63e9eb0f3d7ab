// Window-depth range check (host: ComputePass._check_window_depth_texture): the minimum and
// maximum of a float texture's finite samples, as order-preserving uint keys, so that a texture
// said to hold window depth is checked against [0, 1] with 8 bytes read back, multisampled or not.
// SAMPLES  0: a single-sampled input; n > 1: every one of its n samples.
#version 430
layout(local_size_x = 8, local_size_y = 8) in;

#if SAMPLES
layout(binding = UNIT_DEPTH) uniform sampler2DMS u_depth;
#else
layout(binding = UNIT_DEPTH) uniform sampler2D u_depth;
#endif
layout(std430, binding = BINDING_AUX) buffer Range { uint low; uint high; };
uniform ivec2 u_size;

// Monotonic in the float's value: negatives' bits inverted, positives' sign bit set
// (lsao_gl.compute_pass.from_order_key inverts it).
uint order_key(float v) {
    uint b = floatBitsToUint(v);
    return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

void take(float d) {
    if (isnan(d) || isinf(d)) return;    // non-finite depth is sky, not an error
    uint k = order_key(d);
    atomicMin(low, k);
    atomicMax(high, k);
}

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, u_size))) return;
#if SAMPLES
    for (int i = 0; i < SAMPLES; ++i) take(texelFetch(u_depth, texel, i).r);
#else
    take(texelFetch(u_depth, texel, 0).r);
#endif
}
