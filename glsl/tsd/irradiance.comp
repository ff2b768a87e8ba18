#version 450
// Irradiance map of the optimised path, over the tiles of this frame's culled list: per texel,
// what irradiance.frag computes for the fragment there (the texture-space G-buffer holds its
// position, shading normal, specular scale and pre-scatter albedo, from the material textures
// as that fragment samples them: gbuffer.frag), for gutter texels that of the nearest covered
// texel (so the result is the dilated map). Also stores each light's shadow factor
// (0 where the light is behind the surface) for the surface pass's specular. Shadows: the same
// 3x3 PCF as the raster's (lights.glsl).
// TSM (irradiance_tsm.comp): plus the translucency inputs in texture space (d'Eon et al.
// 2007): the thickness d to the light-facing side (also in alpha, 1 + d mm; the chain does not
// blur it), the back point's map coordinate and how much light this texel lets through.
#extension GL_EXT_control_flow_attributes : require
#define MATERIAL_PUSH_ONLY
layout(local_size_x = 8, local_size_y = 8) in;
#define LIGHT_COUNT_CONSTANT
#include "frame.glsl"

layout(set = 0, binding = 5) uniform sampler2DShadow shadow_maps[MAX_LIGHTS];
layout(set = 0, binding = 6) uniform sampler2D gbuffer_position;
layout(set = 0, binding = 7) uniform sampler2D gbuffer_normal;  // shading normal, specular scale
layout(set = 0, binding = 8) uniform sampler2D gbuffer_albedo;  // albedo^mix, roughness
layout(set = 0, binding = 9) uniform usampler2D nearest;
layout(set = 0, binding = 10, rgba16f) uniform writeonly image2D dst;
layout(set = 0, binding = 11, rgba8) uniform writeonly image2D shadow_dst;
layout(set = 0, binding = 12, std430) readonly buffer Tiles {
    uint tiles[];
};
#ifdef TSM
layout(set = 0, binding = 14) uniform usampler2D tsm_geometry[MAX_LIGHTS];
layout(set = 0, binding = 16, rgba32f) uniform writeonly image2D back_dst;
#endif

#include "brdf.glsl"
#include "lights.glsl"
#include "material.glsl"
#include "sss.glsl"
#include "tsm.glsl"

#ifdef TSM
// Thickness (mm) stored where no light's map holds this texel's back: no light comes through.
const float NO_BACK_MM = 50.0;

#include "tsm_back.glsl"
#endif

void main() {
    uint tile = tiles[pc.extra.w + gl_WorkGroupID.x];
    ivec2 p = ivec2(tile & 0xffffu, tile >> 16) * 8 + ivec2(gl_LocalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    // Covered texels are their own nearest covered texel.
    uint src = texelFetch(nearest, p, 0).r;
    ivec2 q = src == 0xffffffffu ? p : ivec2(int(src % uint(size.x)), int(src / uint(size.x)));
    vec4 position = texelFetch(gbuffer_position, q, 0);
    if (src == 0xffffffffu || position.w <= 0.0) {
        imageStore(dst, p, vec4(0.0));
        imageStore(shadow_dst, p, vec4(0.0));
#ifdef TSM
        imageStore(back_dst, p, vec4(0.0));
#endif
        return;
    }
    vec3 world = position.xyz;
    vec4 normal_spec = texelFetch(gbuffer_normal, q, 0);
    vec4 albedo_rough = texelFetch(gbuffer_albedo, q, 0);
    vec3 n = normalize(normal_spec.xyz);  // (16-bit: its length is off by up to 1e-3)
    float spec_scale = normal_spec.w;
    vec3 e_total = frame.ambient.rgb * PI;
    vec4 shadow = vec4(0.0);
    int count = light_count();
    // Unrolled: every shadow map is indexed by a constant (lights.glsl, shadow_at).
    [[unroll]] for (int i = 0; i < MAX_LIGHTS; i++) {
        if (i >= count) {
            break;
        }
        vec3 l;
        vec3 e;
        light_at(i, world, l, e);
        float n_dot_l = dot(n, l);
        if (n_dot_l <= 0.0) {
            continue;
        }
        vec3 t_in = sss_entry(n_dot_l, spec_scale, albedo_rough.a);
        float sh = shadow_at(i, world, n);
        shadow[i] = sh;
        e_total += e * sh * n_dot_l * t_in;
    }
    vec4 irradiance = vec4(e_total * albedo_rough.rgb, 1.0);
#ifdef TSM
    float d;
    vec2 uv_back;
    float graze;
    // The same back point as the reference path's per-pixel term (tsm_back.glsl), at this texel.
    // (No thickness bound: this pass has no Gaussians; the term is summed in final.comp.)
    if (!tsm_back_point(world, n, pc.extra.y, 0.0, d, uv_back, graze)) {
        d = NO_BACK_MM;
    }
    irradiance.a = 1.0 + d;
    imageStore(back_dst, p, vec4(uv_back, graze, d));
#endif
    imageStore(dst, p, irradiance);
    imageStore(shadow_dst, p, shadow);
}
