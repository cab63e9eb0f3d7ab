#version 430
in vec3 v_normal;
in vec3 v_colour;
in vec2 v_uv;
in float v_view_depth;
// Linear view depth in float32: 24-bit window depth quantises too coarsely for slopes.
layout(location = 0) out float out_view_depth;
#if WRITE_NORMALS
layout(location = 1) out vec4 out_normal;   // view-space unit normal (float target)
#endif
#if WRITE_ALBEDO
layout(location = 2) out vec4 out_albedo;
// The base-colour texture (sRGB, decoded by the sampler), or a white texel when untextured.
uniform sampler2D u_base_colour;
#endif

void main() {
    out_view_depth = v_view_depth;
#if WRITE_NORMALS
    // The surface's own normal, not turned toward the viewer: a back face seen through a hole
    // or crack in a mesh faces away, which tells the AO pass that its open side is hidden.
    out_normal = vec4(normalize(v_normal), 1.0);
#endif
#if WRITE_ALBEDO
    out_albedo = vec4(v_colour * texture(u_base_colour, v_uv).rgb, 1.0);
#endif
}
