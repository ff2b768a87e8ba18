#version 450
// Translucent shadow map texel (Dachsbacher & Stamminger 2003): the light-facing surface's
// position and distance to the light (mm), its UV and object, its normal, and the flux that
// enters it: irradiance (shadowed by opaque occluders, Fresnel-transmitted, pre-scatter albedo)
// times the surface area the texel covers. GEOMETRY (capture_geometry.frag): the UV, object,
// distance and normal only, with no shading (texture-space diffusion's translucency term reads
// nothing else).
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
#include "tsm.glsl"

layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
#ifndef GEOMETRY
layout(location = 3) in vec4 in_tangent;
#endif

// Map coordinate t = (u, 1 - v), object index + 1 (0: no surface, the clear value), distance
// to the light (all that the translucency term needs of the position: GEOMETRY writes no
// position map, and the filter's taps fetch one map less).
#ifdef GEOMETRY
// All of it packed in one texel (tsm.glsl, tsm_geometry_*): one target to write, and one fetch
// per tap of the translucency filter.
layout(location = 0) out uvec4 out_geometry;
#else
layout(location = 0) out vec4 out_position;   // world xyz, distance to the light
layout(location = 1) out vec4 out_uv_object;
layout(location = 2) out vec4 out_normal;
layout(location = 3) out vec4 out_flux;       // rgb: flux entering (irradiance x area), a: area mm^2
#endif

void main() {
    int li = int(pc.extra.x);
    vec3 l;
    vec3 e;
    light_at(li, in_world, l, e);
    float cos_geo = max(abs(dot(normalize(in_normal), l)), 0.1);
#ifndef GEOMETRY
    SurfacePoint s = surface_point(in_world, in_normal, in_uv, in_tangent, true);
    vec3 n = s.n;
    if (dot(n, l) < 0.0) {
        n = -n;
    }
    float n_dot_l = max(dot(n, l), 0.0);
    vec3 t_in = sss_entry(n_dot_l, s.spec_scale, s.roughness);
    // The surface area the texel covers: its cross-section seen from the light (the lateral part
    // of the position's derivatives, exact even across depth discontinuities, where the full
    // derivatives are not) over the cosine of the triangle's own plane (the derivatives' cross
    // product), clamped at grazing angles. The interpolated normal's cosine gave each facet of
    // a coarse mesh its own error in area, and so in flux (on the marble bust, flat splatting of
    // 1024^2 samples was 8.8 % in relative RMSE from texture-space diffusion with it, 3.7 %
    // without).
    vec3 dx = dFdx(in_world);
    vec3 dy = dFdy(in_world);
    vec3 lx = dx - dot(dx, l) * l;
    vec3 ly = dy - dot(dy, l) * l;
    float cross_section = length(cross(lx, ly));
    vec3 facet = cross(dx, dy);
    float cos_facet = max(abs(dot(facet, l)) / max(length(facet), 1e-30), 0.1);
    float area = cross_section / cos_facet;
    vec3 irradiance = e * n_dot_l * t_in * shadow_at(li, in_world, n) * pow(s.albedo, vec3(pc.params.w));
    out_flux = vec4(irradiance * area, area);
#endif
    float dist = light_distance(li, in_world);
#ifndef GEOMETRY
    out_position = vec4(in_world, dist);
#endif
    // The geometric normal (facing the light), not the normal-mapped one: the maps' users want
    // the shape (back-face thickness, splat clusters' coherence), not its fine detail. w: the
    // geometric cosine, so splatting knows how anisotropic the samples' spacing is.
    vec3 ng = normalize(in_normal);
    ng = dot(ng, l) < 0.0 ? -ng : ng;
#ifdef GEOMETRY
    out_geometry = tsm_geometry_pack(vec2(in_uv.x, 1.0 - in_uv.y), pc.extra.y + 1u, dist, ng);
#else
    out_uv_object = vec4(in_uv.x, 1.0 - in_uv.y, float(pc.extra.y) + 1.0, dist);
    out_normal = vec4(ng, cos_geo);
#endif
}
