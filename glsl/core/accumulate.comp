// Accumulation (lsao_gl.accumulation): the running mean of the visibility of frames run with
// run(..., frame=n), whose direction sets turn per frame: mean += (v - mean) * u_weight,
// u_weight = 1 / (frames so far). The first frame is copied as it is.
#version 430
layout(local_size_x = 8, local_size_y = 8) in;

layout(r32f, binding = IMAGE_AUX) uniform readonly image2D u_frame;
layout(r32f, binding = IMAGE_AUX2) uniform image2D u_mean;
uniform ivec2 u_size;
uniform float u_weight;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, u_size))) return;
    float v = imageLoad(u_frame, pixel).r;
    float mean = u_weight == 1.0 ? v : mix(imageLoad(u_mean, pixel).r, v, u_weight);
    imageStore(u_mean, pixel, vec4(mean));
}
