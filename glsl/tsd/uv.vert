#version 450
// Rasterises a mesh in its UV atlas (STRETCH_ONLY: world position only, for tsd_stretch.frag):
// map coordinate t = (u, 1 - v), clip = t * 2 - 1.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;

layout(push_constant) uniform Push {
    mat4 model;
    vec4 albedo;
    vec4 params;
    uvec4 flags;
    uvec4 extra;
} pc;

layout(location = 0) out vec3 out_world;
#ifndef STRETCH_ONLY
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec4 out_tangent;
#endif

void main() {
    vec4 world = pc.model * vec4(in_position, 1.0);
    out_world = world.xyz;
#ifndef STRETCH_ONLY
    out_normal = transpose(inverse(mat3(pc.model))) * in_normal;
    out_uv = in_uv;
    out_tangent = vec4(mat3(pc.model) * in_tangent.xyz, in_tangent.w);
#endif
    vec2 t = vec2(in_uv.x, 1.0 - in_uv.y);
    gl_Position = vec4(t * 2.0 - 1.0, 0.5, 1.0);
}
