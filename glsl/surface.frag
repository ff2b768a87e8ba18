#version 450
#extension GL_EXT_control_flow_attributes : require
// Surface shading from the camera. Baseline (no subsurface scattering): Lambert diffuse with the
// material's total diffuse reflectance (or albedo texture). With TSD defined, the diffuse term
// is the weighted sum of the blurred irradiance levels instead (d'Eon et al. 2007; the
// reference path); with TSD_TEXTURE, that sum as the texture-space final pass wrote it (the
// optimised path). All add GGX specular from shadow-mapped lights.
#include "frame.glsl"

layout(set = 0, binding = 1) uniform sampler2D albedo_tex;
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
layout(set = 0, binding = 3) uniform sampler2D roughness_tex;
layout(set = 0, binding = 4) uniform sampler2D specular_tex;
layout(set = 0, binding = 5) uniform sampler2DShadow shadow_maps[MAX_LIGHTS];

#ifdef TSD
#include "tsd.glsl"
layout(set = 0, binding = 6) uniform sampler2D levels[MAX_GAUSSIANS];
layout(set = 0, binding = 7, std140) uniform TsdBlock {
    TsdParams tsd;
};
layout(set = 0, binding = 8) uniform sampler2D stretch_map;
layout(set = 0, binding = 9) uniform usampler2D foreign_distance;
#endif

#ifdef TSD_TEXTURE
#include "tsd.glsl"
// The exitance sum_i w_i blur_i (+ light through thin parts) per texel, from tsd/final.comp,
// and each light's shadow factor (tsd/irradiance.comp computed it with the irradiance there).
layout(set = 0, binding = 6) uniform sampler2D tsd_exitance;
layout(set = 0, binding = 7, std140) uniform TsdBlock {
    TsdParams tsd;
};
layout(set = 0, binding = 8) uniform sampler2D tsd_shadow;
#ifdef TSM_BACK
// The per-pixel translucency term on the optimised path reads the chain's levels (the irradiance
// map for the narrow Gaussians; tsd/adaptive.rs translucency_levels) and the stretch map at the
// largest resolution (whose texel tsd.params.z counts). With the light-view maps, 25 of the push
// descriptor set's 32 descriptors.
layout(set = 0, binding = 9) uniform sampler2D levels[MAX_GAUSSIANS];
layout(set = 0, binding = 13) uniform sampler2D stretch_map;
#endif
#endif

#ifdef TSM_GATHER
#include "tsd.glsl"
#define TSM_LEVELS 7
layout(set = 0, binding = 6, std140) uniform SssBlock {
    TsdParams tsd;
};
// Level 0 is the TSM itself (flux: rgb flux, a area; position: xyz); levels 1.. are in atlases.
layout(set = 0, binding = 7) uniform sampler2D tsm_flux0[MAX_LIGHTS];
layout(set = 0, binding = 8) uniform sampler2D tsm_pos0[MAX_LIGHTS];
layout(set = 0, binding = 9) uniform sampler2D tsm_flux_atlas[MAX_LIGHTS];
layout(set = 0, binding = 10) uniform sampler2D tsm_pos_atlas[MAX_LIGHTS];
#include "tsm_atlas.glsl"
#endif

#ifdef SPLAT
#include "tsd.glsl"
#include "splat/splat.glsl"
layout(set = 0, binding = 6, std140) uniform SssBlock {
    TsdParams tsd;
};
// Accumulated exitance of the full- and low-resolution splats, and the G-buffers they were
// evaluated at.
layout(set = 0, binding = 7) uniform sampler2D splat_full;
layout(set = 0, binding = 8) uniform sampler2D splat_low;
layout(set = 0, binding = 9) uniform sampler2D gbuffer_full;
layout(set = 0, binding = 10) uniform sampler2D gbuffer_low;
layout(set = 0, binding = 11, std140) uniform SplatView {
    vec4 splat_view;  // x: low-resolution factor (0: none); y: 1 with the near field
};
// The near field's exitance (splat/near.comp): the narrow Gaussians' share, gathered.
layout(set = 0, binding = 12) uniform sampler2D splat_near;
#endif

#ifdef TSM_BACK
layout(set = 0, binding = 11) uniform usampler2D tsm_geometry[MAX_LIGHTS];
#endif

#include "brdf.glsl"
#include "lights.glsl"
#include "material.glsl"
#include "sss.glsl"
#include "tsm.glsl"
#ifdef TSM_BACK
#include "tsm_back.glsl"
#endif

#ifdef TSM_GATHER
// Sum of Gaussians R(r) at offset d from a source spread over `area` mm^2 of surface: each
// Gaussian widened by the variance of the source's footprint, so sparse samples keep their
// energy. A light-view texel's footprint is a rectangle: cs = area cos_l across the light
// (its cross-section) by area / cos_l along `along`, the light's direction on the surface
// (cos_l: the light's cosine there). Its variances are cs / 12 and area / (12 cos_l). The
// isotropic area / 12 that stood for both gathered too much where the light grazes: on a
// plane lit at n.l 0.3, 5 % more red than tsd, splatting and the baseline's model, and more the
// finer the map (3.5 % at 1024², 5.8 % at 4096²); at normal incidence the two are the same.
// On the finest level, Gaussians narrower than a texel are widened to the texel along each
// axis: point samples a texel apart cannot resolve them, and their sum would depend on where
// the point falls between texels (moire rings); the energy is unchanged.
vec3 profile(vec3 d, vec3 along, float cos_l, float area, bool finest) {
    float da = dot(d, along);
    float da2 = da * da;
    float dp2 = max(dot(d, d) - da2, 0.0);
    float ext_p = area * cos_l;  // squared extents of the footprint
    float ext_a = area / cos_l;
    vec3 sum = vec3(0.0);
    int k = int(tsd.params.x);
    for (int i = 0; i < k; i++) {
        float vp = tsd.weights[i].a + ext_p / 12.0;
        float va = tsd.weights[i].a + ext_a / 12.0;
        if (finest) {
            vp = max(vp, ext_p);
            va = max(va, ext_a);
        }
        sum += tsd.weights[i].rgb * exp(-0.5 * (da2 / va + dp2 / vp)) / (2.0 * PI * sqrt(va * vp));
    }
    return sum;
}

// Dachsbacher & Stamminger 2003: the exitance at `world` (normal n) gathered from every light's
// TSM, hierarchically. At level l the samples are the 6x6 texels that are children of the 3x3
// block around the point one level up, minus the 3x3 block around it at level l (already
// covered by the finer levels), so every texel of the map is counted exactly once, finely near
// the point. The footprints' orientation is taken at `world`: its neighbourhood is the surface
// the samples lie on (the light's cosine clamped at 0.1, as the capture's area is).
vec3 gathered_exitance(vec3 world, vec3 n) {
    vec3 m = vec3(0.0);
    int count = int(frame.camera_position.w);
    for (int li = 0; li < count; li++) {
        if (frame.lights[li].shadow_params.w < 0.5) {
            continue;
        }
        vec2 uv;
        if (!tsm_project(li, world, uv)) {
            continue;
        }
        vec3 to_light;
        vec3 e;
        light_at(li, world, to_light, e);
        float cos_l = clamp(abs(dot(n, to_light)), 0.1, 1.0);
        vec3 t = to_light - dot(to_light, n) * n;
        vec3 along = dot(t, t) > 1e-8 ? normalize(t) : vec3(0.0);
        int size0 = textureSize(tsm_flux0[li], 0).x;
        for (int l = 0; l < TSM_LEVELS; l++) {
            ivec2 size = ivec2(size0 >> l);
            ivec2 o = tsm_atlas_offset(l, size0);
            ivec2 c = ivec2(uv * vec2(size));
            ivec2 c_up = c / 2;
            ivec2 lo = 2 * (c_up - 1);
            for (int y = 0; y < 6; y++) {
                for (int x = 0; x < 6; x++) {
                    ivec2 q = lo + ivec2(x, y);
                    if (l > 0 && all(lessThanEqual(abs(q - c), ivec2(1)))) {
                        continue;
                    }
                    if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
                        continue;
                    }
                    vec4 f = l == 0 ? texelFetch(tsm_flux0[li], q, 0) : texelFetch(tsm_flux_atlas[li], o + q, 0);
                    if (f.a <= 0.0) {
                        continue;
                    }
                    vec3 d = (l == 0 ? texelFetch(tsm_pos0[li], q, 0).xyz : texelFetch(tsm_pos_atlas[li], o + q, 0).xyz) - world;
                    m += f.rgb * profile(d, along, cos_l, f.a, l == 0);
                }
            }
        }
    }
    return m;
}
#endif

#ifdef TSM_BACK
// Light through the object from its light-facing side (d'Eon et al. 2007, modified TSM): for
// the light whose translucent shadow map gives the smallest thickness d (mm) at this point
// (tsm_back.glsl), returns sum_i max(t_i exp(-d^2 / 2 v_i) - w_i Q(uv_mm / sigma_i), 0)
// blur_i(uv_back): where the back point is near in UV space, the blurred level already carries
// part of its light.
vec3 transmitted_exitance(vec3 world, vec3 n_front, vec2 t_front, float mm_per_texel) {
    float best_d;
    vec2 best_uv;
    float best_graze;
    vec3 result = vec3(0.0);
    int k = int(tsd.params.x);
    float v_max = 0.0;
    for (int i = 0; i < k; i++) {
        v_max = max(v_max, tsd.weights[i].a);
    }
    if (!tsm_back_point(world, n_front, pc.extra.y, sqrt(v_max), best_d, best_uv, best_graze)) {
        return result;
    }
    float uv_mm = length((best_uv - t_front) * tsd.params.z) * mm_per_texel;
    // The weights are fitted from tsd.params.w up (thinner, the slab model is not valid): do not
    // extrapolate below it.
    best_d = max(best_d, tsd.params.w);
    // Where the back point is also near along the surface (around a thin rim, UV-connected),
    // the blurred level at the front already carries the light that entered beyond uv_mm, the
    // tail w_i Q(uv_mm / sigma_i) (blur_beyond; the kernel's value there, w_i G(v_i, uv_mm),
    // would take away most of the light through a rim: tests/tsm.rs folded plate): add only
    // what the shorter path through the part gives beyond that. uv_mm is at least the
    // through distance there (a geodesic is no shorter than the chord); across a UV seam it is
    // large and the term is the whole transmission.
    // Unrolled: every level is indexed by a constant, which lavapipe's samplers need to be fast
    // (a tenth of the surface pass on skin.toml).
    [[unroll]] for (int i = 0; i < MAX_GAUSSIANS; i++) {
        if (i >= k) {
            break;
        }
        float v = tsd.weights[i].a;
        float across = exp(-best_d * best_d / (2.0 * v));
        // A level whose Gaussian has fallen under 1e-4 of its peak across the part adds under
        // 1e-4 of its weight times its level (the narrow levels through all but the thinnest
        // parts): its fetch is skipped, which pays where a SIMD group of pixels agrees
        // (lavapipe runs a branch for the whole group).
        if (across < 1e-4) {
            continue;
        }
        vec3 through = tsd.transmit[i].rgb * across;
        vec3 along = tsd.weights[i].rgb * blur_beyond(uv_mm, sqrt(v));
        result += max(through - along, vec3(0.0)) * texture(levels[i], best_uv).rgb;
    }
    return result * best_graze;
}
#endif

#ifdef SPLAT
// The splatted exitance at this pixel: the near field and the full-resolution splats plus the
// low-resolution ones, upsampled from the 2x2 low-resolution texels around the pixel with
// weights that fall off with the distance between their surface points and this one (and are
// zero across objects), so wide scattering does not bleed over silhouettes.
vec3 splat_exitance() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 m = texelFetch(splat_full, p, 0).rgb;
    if (splat_view.y > 0.5) {
        m += texelFetch(splat_near, p, 0).rgb;
    }
    float f = splat_view.x;
    if (f < 1.0) {
        return m;
    }
    vec4 g = texelFetch(gbuffer_full, p, 0);
    if (g.w < 0.5) {
        return m;
    }
    ivec2 size = textureSize(splat_low, 0);
    vec2 q = gl_FragCoord.xy / f - 0.5;
    ivec2 b = ivec2(floor(q));
    vec2 t = q - vec2(b);
    float s = frame.ambient.w * distance(frame.camera_position.xyz, g.xyz) * f;
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (int j = 0; j < 4; j++) {
        ivec2 o = ivec2(j & 1, j >> 1);
        ivec2 c = clamp(b + o, ivec2(0), size - 1);
        vec4 gq = texelFetch(gbuffer_low, c, 0);
        if (abs(gq.w - g.w) > 0.25) {
            continue;
        }
        vec3 d = gq.xyz - g.xyz;
        float w = (o.x == 1 ? t.x : 1.0 - t.x) * (o.y == 1 ? t.y : 1.0 - t.y) * exp(-dot(d, d) / (2.0 * s * s)) + 1e-6;
        sum += w * texelFetch(splat_low, c, 0).rgb;
        wsum += w;
    }
    return wsum > 0.0 ? m + sum / wsum : m;
}
#endif

layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;

// Irradiance from light bounced off other surfaces (src/render/bounce.rs; surface.vert BOUNCE).
layout(location = 4) in vec3 in_bounce;

layout(location = 0) out vec4 out_color;

void main() {
    SurfacePoint s = surface_point(in_world, in_normal, in_uv, in_tangent, gl_FrontFacing);
    vec3 v = normalize(frame.camera_position.xyz - in_world);
    float n_dot_v = max(dot(s.n, v), 1e-4);
    // Exit through the boundary (sss.glsl): Fresnel-shaped, normalised to the exitance.
    vec3 t_out = sss_exit(n_dot_v, s.spec_scale);

    vec3 color = vec3(0.0);
    int count = int(frame.camera_position.w);
#ifdef TSD
    vec2 t = vec2(in_uv.x, 1.0 - in_uv.y);
    // Seam fallback: where a level's blur footprint (2 sigma, in texels: beyond it a half-plane
    // holds 2.3% of the kernel's weight) reaches texels of
    // another chart, that level is replaced by the widest narrower level that fits, blended
    // smoothly; the weights (and so the energy) stay the same.
    vec2 st = texture(stretch_map, t).xy;
    float mm_per_texel = max(max(st.x, st.y), 1e-6);
    ivec2 fsize = textureSize(foreign_distance, 0);
    float safe = float(texelFetch(foreign_distance, clamp(ivec2(t * vec2(fsize)), ivec2(0), fsize - 1), 0).r);
    int k = int(tsd.params.x);
    vec3 c = texture(levels[0], t).rgb;
    vec3 exitance = tsd.weights[0].rgb * c;
    float reach_prev = 2.0 * sqrt(tsd.weights[0].a) / mm_per_texel;
    for (int i = 1; i < k; i++) {
        float reach = 2.0 * sqrt(tsd.weights[i].a) / mm_per_texel;
        float f = clamp((safe - reach_prev) / max(reach - reach_prev, 1e-3), 0.0, 1.0);
        c = mix(c, texture(levels[i], t).rgb, f);
        exitance += tsd.weights[i].rgb * c;
        reach_prev = reach;
    }
#ifdef TSM_BACK
    exitance += transmitted_exitance(in_world, s.n, t, mm_per_texel);
#endif
    color += exitance * pow(s.albedo, vec3(1.0 - tsd.params.y)) * t_out / PI;
#elif defined(TSD_TEXTURE)
    vec2 t = vec2(in_uv.x, 1.0 - in_uv.y);
    vec3 exitance = texture(tsd_exitance, t).rgb;
#ifdef TSM_BACK
    vec2 st = texture(stretch_map, t).xy;
    exitance += transmitted_exitance(in_world, s.n, t, max(max(st.x, st.y), 1e-6));
#endif
    color += exitance * pow(s.albedo, vec3(1.0 - tsd.params.y)) * t_out / PI;
    // The texture-space shadow factors serve the specular below (MAX_LIGHTS = 4 channels).
    vec4 shadows = texture(tsd_shadow, t);
#elif defined(TSM_GATHER) || defined(SPLAT)
    // Ambient light reflects like the other techniques' (it enters their irradiance maps): with
    // the set's total reflectance sum(w_i), the albedo and the exit transmission.
    vec3 total = vec3(0.0);
    for (int i = 0; i < int(tsd.params.x); i++) {
        total += tsd.weights[i].rgb;
    }
#ifdef SPLAT
    vec3 exitance = splat_exitance();
#else
    vec3 exitance = gathered_exitance(in_world, normalize(in_normal));
#endif
    color += (exitance * pow(s.albedo, vec3(1.0 - tsd.params.y)) / PI + frame.ambient.rgb * total * s.albedo) * t_out;
#else
    color += frame.ambient.rgb * s.albedo;
#endif
    // The bounce light enters here as diffuse light (the boundary's diffuse transmission, which
    // the exit's normalisation is) and leaves with the material's total diffuse reflectance:
    // it is smooth over the profile's width, so it is not blurred again.
#if defined(TSD) || defined(TSD_TEXTURE)
    vec3 bounce_rho = vec3(0.0);
    for (int i = 0; i < int(tsd.params.x); i++) {
        bounce_rho += tsd.weights[i].rgb;
    }
    bounce_rho *= s.albedo;
#elif defined(TSM_GATHER) || defined(SPLAT)
    vec3 bounce_rho = total * s.albedo;
#else
    vec3 bounce_rho = s.albedo;
#endif
    float c_bounce = clamp(n_dot_v, 0.0, 1.0);
    // Plus its specular reflection, as if it came evenly from the hemisphere: the boundary
    // reflects F(n.v) of it towards the viewer.
    vec3 bounce_reflect = bounce_rho * sss_boundary(c_bounce, c_bounce, s.spec_scale)
                          + vec3(s.spec_scale * fresnel_dielectric(c_bounce, pc.params.y));
    color += bounce_reflect * in_bounce / PI;
    for (int i = 0; i < count; i++) {
        vec3 l;
        vec3 e;
        light_at(i, in_world, l, e);
        float n_dot_l = dot(s.n, l);
        if (n_dot_l <= 0.0) {
            continue;
        }
        float spec = s.spec_scale * specular_term(s.n, v, l, s.roughness, pc.params.y);
#if defined(TSD_TEXTURE)
        // Inside a penumbra (and where the map's texels straddle a shadow edge) the texel's
        // factor is too coarse for a highlight: those pixels filter the shadow map themselves.
        // So do highlights brighter than a white Lambertian surface: there the texel's factor
        // (from a G-buffer texel a little off this pixel's point, or a gutter texel's nearest
        // covered one) could switch off a highlight that one pixel of polished marble shows
        // (on marble.toml one such pixel held 92 % of the squared error against the reference).
        float sh = shadows[i];
        if ((sh > 0.002 && sh < 0.998) || spec > 1.0 / PI) {
            sh = shadow_at(i, in_world, s.n);
        }
#else
        float sh = shadow_at(i, in_world, s.n);
#endif
#if defined(TSD) || defined(TSD_TEXTURE) || defined(TSM_GATHER) || defined(SPLAT)
        color += e * sh * vec3(spec);
#else
        vec3 t_in = sss_entry(n_dot_l, s.spec_scale, s.roughness);
        color += e * sh * (s.albedo / PI * n_dot_l * t_in * t_out + vec3(spec));
#endif
    }
    out_color = vec4(color, 1.0);
}
