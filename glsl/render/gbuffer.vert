// G-buffer stage: world-space triangles -> view-space normal and albedo, hardware depth.
#version 430
uniform mat4 u_view;
uniform mat4 u_projection;
in vec3 in_position;
in vec3 in_normal;
in vec3 in_colour;
in vec2 in_uv;
out vec3 v_normal;
out vec3 v_colour;
out vec2 v_uv;
out float v_view_depth;

void main() {
    vec4 view_pos = u_view * vec4(in_position, 1.0);
    v_normal = mat3(u_view) * in_normal;   // the view matrix is rigid: no inverse transpose needed
    v_colour = in_colour;
    v_uv = in_uv;
    v_view_depth = -view_pos.z;
    gl_Position = u_projection * view_pos;
}
