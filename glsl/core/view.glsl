// Shared by every screen-space pass: view-space reconstruction, sky, falloff, the view z image,
// and the dispatch order. Constants and binding points come from lsao_gl/constants.py (#defines).

// Variant switches the host may leave out (an undefined macro in #if is an error on some drivers).
#ifndef FALLOFF_QUADRATIC
#define FALLOFF_QUADRATIC 0
#endif
#ifndef ESTIMATOR
#define ESTIMATOR 0
#endif
#ifndef BENT_NORMALS
#define BENT_NORMALS 0
#endif
#ifndef VIEW_Z_FROM_DEPTH
#define VIEW_Z_FROM_DEPTH 0
#endif
#ifndef SAMPLES
#define SAMPLES 0
#endif
#ifndef LINEAR_DEPTH
#define LINEAR_DEPTH 0
#endif
//
// Conventions
//   view space: right-handed, camera at the origin looking down -z (OpenGL).
//   texel coordinates: integer indices, row 0 at the bottom (GL order); centres at +0.5.
//   The linear view-z texture holds view-space z (negative in front of a perspective eye);
//   sky is stored as SKY_Z so that one comparison tells it apart from any real point.

bool is_sky(float z) { return !(z < SKY_LIMIT); }   // also true for NaN

// Per-run values, one std140 block (lsao_gl/uniform_block.py FRAME). The projection is in the
// math convention (clip = M * view); only these entries may be non-zero besides the fixed
// zeros checked on the host.
#include "core/frame_block.glsl"

vec3 view_position(vec2 texel_centre, float z) {
    vec2 ndc = 2.0 * texel_centre / vec2(u_input_size) - 1.0;
    float w = u_proj_w.x * z + u_proj_w.y;
    vec2 xy = (ndc * w - u_proj_shear * z - u_proj_offset) / u_proj_scale;
    return vec3(xy, z);
}

vec3 view_position_at(ivec2 texel, float z) { return view_position(vec2(texel) + 0.5, z); }

// Depth across a plane is affine in screen space in this quantity: 1/z for a perspective
// projection, z for an orthographic one (lines interpolate in it, blocks average in it).
float affine_depth(float z) { return u_proj_w.x == 0.0 ? z : 1.0 / z; }
float from_affine(float a) { return u_proj_w.x == 0.0 ? a : 1.0 / a; }

// Unit vector from a point toward the viewer: the eye for perspective, +z for orthographic.
vec3 toward_eye(vec3 p) {
    if (u_proj_w.x == 0.0) return vec3(0.0, 0.0, 1.0);
    float len = length(p);
    return len > 0.0 ? -p / len : vec3(0.0, 0.0, 1.0);
}

// The app's depth (window-space or linear; SAMPLES > 1: multisampled) as view z, sky SKY_Z: what
// linearize.comp stores, and what the stages of a pass that skips it (VIEW_Z_FROM_DEPTH) read.
#if defined(VIEW_Z_WRITER) || VIEW_Z_FROM_DEPTH
#if SAMPLES
layout(binding = UNIT_DEPTH) uniform sampler2DMS u_depth;
#else
layout(binding = UNIT_DEPTH) uniform sampler2D u_depth;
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

// A multisampled texel resolves to the nearest of its samples (the largest view z that is not
// sky): a pixel keeps one real surface, the one in front, instead of an average that lies on
// none (a floating ridge at every silhouette), and a silhouette's occluder keeps its pixels.
float depth_view_z(ivec2 texel) {
#if SAMPLES
    float z = SKY_Z;
    for (int i = 0; i < SAMPLES; ++i) {
        float zi = view_z_of(texelFetch(u_depth, texel, i).r);
        if (zi != SKY_Z && (z == SKY_Z || zi > z)) z = zi;
    }
    return z;
#else
    return view_z_of(texelFetch(u_depth, texel, 0).r);
#endif
}
#endif

// View z per input texel, written by linearize.comp (the reduced pass's by downsample.comp). An
// image rather than a texture or a storage buffer: the passes fetch single texels by integer
// index, and on llvmpipe an image load costs less than either (the reduced sweep 0.89x its time
// with a buffer); on a GPU it reads the same 4 bytes. A pass whose full-resolution stages read
// each texel's depth about once (a reduced resolution's downsample and upsample) skips the
// linearize and its image: they linearize the app's depth where they read it.
#ifdef VIEW_Z_WRITER
layout(r32f, binding = IMAGE_VIEW_Z) uniform writeonly image2D u_view_z;
#elif VIEW_Z_FROM_DEPTH
float fetch_z(ivec2 texel) { return depth_view_z(texel); }
#else
layout(r32f, binding = IMAGE_VIEW_Z) uniform readonly image2D u_view_z;

float fetch_z(ivec2 texel) { return imageLoad(u_view_z, texel).r; }
#endif

// The view z of the 2 x 2 texels from `first`: (0, 0), (1, 0), (0, 1), (1, 1), clamped to the
// input's edges. Where a stage linearizes the app's depth itself, one gather (as XeGTAO's
// prefilter reads its raw depth; on llvmpipe about a third of four fetches' time).
#ifndef VIEW_Z_WRITER
vec4 fetch_z_2x2(ivec2 first) {
#if VIEW_Z_FROM_DEPTH && !SAMPLES
    // the gather's components are its footprint's (0, 1), (1, 1), (1, 0), (0, 0)
    vec4 d = textureGather(u_depth, vec2(first + 1) / vec2(u_input_size)).wzxy;
    return vec4(view_z_of(d.x), view_z_of(d.y), view_z_of(d.z), view_z_of(d.w));
#else
    ivec2 last = u_input_size - 1;
    return vec4(fetch_z(min(first, last)), fetch_z(min(first + ivec2(1, 0), last)),
                fetch_z(min(first + ivec2(0, 1), last)), fetch_z(min(first + 1, last)));
#endif
}
#endif

float falloff(float dist) {
    float r2 = u_radius * u_radius;
#if FALLOFF_QUADRATIC
    return max(0.0, 1.0 - dist * dist / r2);
#else
    return r2 / (r2 + dist * dist);
#endif
}

// Workgroups are visited in a scrambled order (a bijective stride through them): neighbouring
// lines and tiles often share work (sky above, geometry below), and schedulers that hand each
// thread a contiguous range of workgroups (llvmpipe) would otherwise put all of it on one core.
// A one-dimensional count of groups is folded into x and y by the host so that no dimension
// exceeds GL_MAX_COMPUTE_WORK_GROUP_COUNT; the flat index is y * x_count + x.
uniform int u_group_count;    // groups the pass needs (the folded grid may hold a few more)
uniform int u_group_stride;   // coprime with u_group_count

// -1 for the padding groups of a folded grid.
int scrambled_group() {
    uint flat_group = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    if (flat_group >= uint(u_group_count)) return -1;
    return int((flat_group * uint(u_group_stride)) % uint(u_group_count));
}
