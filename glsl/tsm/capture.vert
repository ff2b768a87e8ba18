#version 450
// Translucent shadow map: subsurface objects seen from light `pc.extra.x`. GEOMETRY
// (capture_geometry.vert): without the tangent, which only the flux's shading needs.
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
#ifndef GEOMETRY
layout(location = 3) in vec4 in_tangent;
#endif

layout(push_constant) uniform Push {
    mat4 model;
    vec4 albedo;
    vec4 params;
    uvec4 flags;
    uvec4 extra;
} pc;

layout(location = 0) out vec3 out_world;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
#ifndef GEOMETRY
layout(location = 3) out vec4 out_tangent;
#endif

void main() {
    vec4 world = pc.model * vec4(in_position, 1.0);
    out_world = world.xyz;
    out_normal = transpose(inverse(mat3(pc.model))) * in_normal;
    out_uv = in_uv;
#ifndef GEOMETRY
    out_tangent = vec4(mat3(pc.model) * in_tangent.xyz, in_tangent.w);
#endif
    gl_Position = frame.lights[pc.extra.x].tsm_matrix * world;
}
