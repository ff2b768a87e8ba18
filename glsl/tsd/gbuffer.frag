#version 450
// Texture-space G-buffer of the optimised path (rendered once per size class, with uv.vert):
// per texel, what the irradiance raster's fragment there computes before lighting: world
// position (coverage in w), the shading normal (normal-mapped, as `surface_point` with the front
// face) and the specular scale, the pre-scatter albedo albedo^mix and the roughness. The objects
// are rigid and static and the materials fixed, so the per-frame irradiance pass
// (irradiance.comp) lights these texels in a compute pass, with no mesh raster and no material
// texture fetch. The textures are sampled as in irradiance.frag: one fragment per map texel,
// implicit derivatives.
layout(set = 0, binding = 1) uniform sampler2D albedo_tex;
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
layout(set = 0, binding = 3) uniform sampler2D roughness_tex;
layout(set = 0, binding = 4) uniform sampler2D specular_tex;

#include "material.glsl"

layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;
layout(location = 0) out vec4 out_position;  // world (mm), 1
layout(location = 1) out vec4 out_normal;    // shading normal, specular scale
layout(location = 2) out vec4 out_albedo;    // albedo^mix (pre-scatter), roughness

void main() {
    SurfacePoint s = surface_point(in_world, in_normal, in_uv, in_tangent, true);
    out_position = vec4(in_world, 1.0);
    out_normal = vec4(s.n, s.spec_scale);
    out_albedo = vec4(pow(s.albedo, vec3(pc.params.w)), s.roughness);
}
