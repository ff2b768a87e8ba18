#version 450
// Visibility pre-pass of the optimised texture-space diffusion: every object from the camera,
// passing on the map coordinate, and with WORLD (cull_gbuffer_world.vert) the world position.
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 2) in vec2 in_uv;

layout(push_constant) uniform Push {
    mat4 model;
    vec4 albedo;
    vec4 params;
    uvec4 flags;
    uvec4 extra;
} pc;

#ifdef WORLD
layout(location = 0) out vec3 out_world;
#endif
layout(location = 1) out vec2 out_t;

void main() {
    vec4 world = pc.model * vec4(in_position, 1.0);
#ifdef WORLD
    out_world = world.xyz;
#endif
    out_t = vec2(in_uv.x, 1.0 - in_uv.y);
    gl_Position = frame.view_proj * world;
}
