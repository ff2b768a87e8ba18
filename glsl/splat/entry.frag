#version 450
// Camera G-buffer of hierarchical splatting with its near field: each pixel's surface position
// (mm) and object, and the irradiance that enters there (W mm^-2, summed over the lights:
// shadowed, Fresnel-transmitted, with the pre-scatter albedo), which is what a light-view
// sample's flux is per unit area (tsm/capture.frag). near.comp gathers the narrow Gaussians from
// it.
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

layout(location = 0) out vec4 out_position;  // xyz: world position (mm); w: object index + 1
layout(location = 1) out vec4 out_entry;     // rgb: entering irradiance (W mm^-2) times a;
                                             // a: the pixel's relative surface area

void main() {
    out_position = vec4(in_world, float(pc.extra.y) + 1.0);
    SurfacePoint s = surface_point(in_world, in_normal, in_uv, in_tangent, gl_FrontFacing);
    vec3 sum = vec3(0.0);
    int count = int(frame.camera_position.w);
    for (int i = 0; i < count; i++) {
        vec3 l;
        vec3 e;
        light_at(i, in_world, l, e);
        float n_dot_l = dot(s.n, l);
        if (n_dot_l <= 0.0) {
            continue;
        }
        sum += e * n_dot_l * sss_entry(n_dot_l, s.spec_scale, s.roughness) * shadow_at(i, in_world, s.n);
    }
    // The surface area the pixel covers (the triangle's own plane: derivatives stay within one
    // triangle), over (frame.ambient.w x distance)^2 (a camera-facing pixel's on the view axis;
    // near.comp normalises, so only the ratio between neighbours counts), clamped at grazing
    // angles as the light-view samples' areas are.
    float spx = frame.ambient.w * distance(frame.camera_position.xyz, in_world);
    float area = min(length(cross(dFdx(in_world), dFdy(in_world))) / max(spx * spx, 1e-30), 10.0);
    out_entry = vec4(sum * pow(s.albedo, vec3(pc.params.w)) * area, area);
}
