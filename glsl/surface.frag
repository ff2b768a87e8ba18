#version 450
// Baseline surface shading without subsurface scattering: Lambert diffuse with the material's
// total diffuse reflectance (or albedo texture) plus GGX specular, shadow-mapped lights.
#include "frame.glsl"

layout(set = 0, binding = 1) uniform sampler2D albedo_tex;
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
layout(set = 0, binding = 3) uniform sampler2D roughness_tex;
layout(set = 0, binding = 4) uniform sampler2D specular_tex;
layout(set = 0, binding = 5) uniform sampler2DShadow shadow_maps[MAX_LIGHTS];

#include "brdf.glsl"
#include "lights.glsl"

layout(push_constant) uniform Push {
    mat4 model;
    vec4 albedo;
    vec4 params;
    uvec4 flags;
} pc;

layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;

layout(location = 0) out vec4 out_color;

void main() {
    // OBJ convention: v = 0 at the bottom row, so flip for Vulkan's top-left texture origin.
    vec2 uv = vec2(in_uv.x, 1.0 - in_uv.y);
    vec3 n = normalize(in_normal);
    vec3 v = normalize(frame.camera_position.xyz - in_world);
    if (!gl_FrontFacing) {
        n = -n;
    }
    if (pc.flags.y != 0u) {
        vec3 t = in_tangent.xyz - n * dot(n, in_tangent.xyz);
        if (dot(t, t) > 1e-12) {
            t = normalize(t);
            vec3 b = cross(n, t) * (in_tangent.w < 0.0 ? -1.0 : 1.0);
            vec3 tn = texture(normal_tex, uv).xyz * 2.0 - 1.0;
            n = normalize(t * tn.x + b * tn.y + n * tn.z);
        }
    }
    vec3 albedo = pc.albedo.rgb;
    if (pc.flags.x != 0u) {
        albedo *= texture(albedo_tex, uv).rgb;
    }
    float roughness = pc.params.x;
    if (pc.flags.z != 0u) {
        roughness *= texture(roughness_tex, uv).g;
    }
    roughness = clamp(roughness, 0.02, 1.0);
    float spec_scale = pc.params.z;
    if (pc.flags.w != 0u) {
        spec_scale *= texture(specular_tex, uv).r;
    }
    float f0 = f0_from_eta(pc.params.y);
    float n_dot_v = max(dot(n, v), 1e-4);
    // Energy: light reflected at the surface (Fresnel) does not enter the diffuse layer.
    float t_out = 1.0 - spec_scale * fresnel_schlick(n_dot_v, f0);

    vec3 color = frame.ambient.rgb * albedo;
    int count = int(frame.camera_position.w);
    for (int i = 0; i < count; i++) {
        vec3 l;
        vec3 e;
        light_at(i, in_world, l, e);
        float n_dot_l = dot(n, l);
        if (n_dot_l <= 0.0) {
            continue;
        }
        float s = shadow_at(i, in_world, n);
        float t_in = 1.0 - spec_scale * fresnel_schlick(n_dot_l, f0);
        vec3 diffuse = albedo / PI * n_dot_l * t_in * t_out;
        float spec = spec_scale * specular_term(n, v, l, roughness, f0);
        color += e * s * (diffuse + vec3(spec));
    }
    out_color = vec4(color, 1.0);
}
