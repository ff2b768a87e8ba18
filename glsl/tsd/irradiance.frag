#version 450
// Irradiance map: per texel, the irradiance transmitted into the surface from every light,
// shadow-mapped, after the specular reflection took its share (1 - F), times the pre-scatter
// albedo albedo^mix. Alpha = 1 marks covered texels (the dilation pass fills the rest).
#include "frame.glsl"

layout(set = 0, binding = 1) uniform sampler2D albedo_tex;
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
layout(set = 0, binding = 3) uniform sampler2D roughness_tex;
layout(set = 0, binding = 4) uniform sampler2D specular_tex;
layout(set = 0, binding = 5) uniform sampler2DShadow shadow_maps[MAX_LIGHTS];

#include "brdf.glsl"
#include "lights.glsl"
#include "material.glsl"
#include "sss.glsl"

layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;
layout(location = 0) out vec4 out_irradiance;

void main() {
    SurfacePoint s = surface_point(in_world, in_normal, in_uv, in_tangent, true);
    vec3 e_total = frame.ambient.rgb * PI;
    int count = int(frame.camera_position.w);
    for (int i = 0; i < count; i++) {
        vec3 l;
        vec3 e;
        light_at(i, in_world, l, e);
        float n_dot_l = dot(s.n, l);
        if (n_dot_l <= 0.0) {
            continue;
        }
        vec3 t_in = sss_entry(n_dot_l, s.spec_scale, s.roughness);
        e_total += e * shadow_at(i, in_world, s.n) * n_dot_l * t_in;
    }
    float mix_pre = pc.params.w;
    out_irradiance = vec4(e_total * pow(s.albedo, vec3(mix_pre)), 1.0);
}
