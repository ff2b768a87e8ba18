// The back point of a thin part, from the translucent shadow maps (d'Eon et al. 2007, modified
// TSM). Needs frame.glsl, lights.glsl, tsm.glsl and the geometry-only light-view maps
// tsm_geometry (one per light; packed as tsm.glsl describes). Shared by the per-pixel term
// (surface.frag, TSM_BACK) and the texture-space one (tsd/irradiance.comp, TSM), so the two
// differ only in where they evaluate.
#ifndef LUCENT_TSM_BACK_GLSL
#define LUCENT_TSM_BACK_GLSL

// For the light whose map gives the smallest thickness d (mm) at `world` and lets light through
// (the front faces away from it, the back is not grazed): d, the back point's map coordinate
// and the weight that lets the light through. False where no light does.
// The thickness is filtered over 5x5 taps two TSM texels apart on `object`, so map texels and
// depth quantisation do not show.
// `sigma_max`: the widest Gaussian's standard deviation (mm; 0: no bound). Where the centre
// tap's thickness shows no light can come through (tsm.glsl, TSM_OPAQUE_SIGMAS), the filter is
// skipped.
bool tsm_back_point(vec3 world, vec3 n_front, uint object, float sigma_max, out float best_d, out vec2 best_uv,
                    out float best_graze) {
    best_d = 1e30;
    best_uv = vec2(0.0);
    best_graze = 0.0;
    int count = light_count();
    for (int i = 0; i < count; i++) {
        if (frame.lights[i].shadow_params.w < 0.5) {
            continue;
        }
        vec3 l;
        vec3 e;
        light_at(i, world, l, e);
        // Only where the front faces away from this light: a lit point's light is local
        // scattering (already in the blurred levels), and near the terminator m is noise. The
        // term fades in over n.l from 0 to -0.1, enough to hide that noise (skin-backlit). A
        // fade down to -0.25 took 5 points of the light through the ear's parts thinner than
        // 10 mm against a path tracer's (scenes/compare/skin-ear.toml: 0.47 of the reference
        // now, 0.68 of it without the light that crosses the air between folds).
        float away = clamp(-10.0 * dot(n_front, l), 0.0, 1.0);
        if (away <= 0.0) {
            continue;
        }
        vec2 uv_l;
        if (!tsm_project(i, world, uv_l)) {
            continue;
        }
        ivec2 size = textureSize(tsm_geometry[i], 0);
        ivec2 c = ivec2(uv_l * vec2(size));
        // The centre tap must be this object (below, centre_ok): without it, no filtering.
        uvec4 centre_g = texelFetch(tsm_geometry[i], clamp(c, ivec2(0), size - 1), 0);
        if (tsm_geometry_object(centre_g) != object + 1u) {
            continue;
        }
        vec2 centre_uv = tsm_geometry_uv(centre_g);
        float centre_dist = tsm_geometry_distance(centre_g);
        if (sigma_max > 0.0 && light_distance(i, world) - centre_dist - 2.0 > TSM_OPAQUE_SIGMAS * sigma_max) {
            continue;
        }
        float sum = 0.0;
        float wsum = 0.0;
        vec3 nb = vec3(0.0);
        // The back UV is averaged only over taps near the centre tap's UV: averaging across a
        // UV seam or a pole would land in an unrelated part of the atlas.
        vec2 uvb = vec2(0.0);
        float uvb_w = 0.0;
        bool centre_ok = false;
        for (int y = -2; y <= 2; y++) {
            for (int x = -2; x <= 2; x++) {
                ivec2 q = clamp(c + 2 * ivec2(x, y), ivec2(0), size - 1);
                uvec4 g = texelFetch(tsm_geometry[i], q, 0);
                if (tsm_geometry_object(g) != object + 1u) {
                    continue;
                }
                float dq = tsm_geometry_distance(g);
                // Taps across a depth discontinuity (another part of the object, seen past the
                // silhouette) would mix unrelated thicknesses.
                if (abs(dq - centre_dist) > 2.0) {
                    continue;
                }
                centre_ok = centre_ok || (x == 0 && y == 0);
                float w = exp(-0.5 * float(x * x + y * y));
                sum += w * dq;
                nb += w * tsm_geometry_normal(g);
                vec2 uvq = tsm_geometry_uv(g);
                if (length(uvq - centre_uv) < 0.01) {
                    uvb += w * uvq;
                    uvb_w += w;
                }
                wsum += w;
            }
        }
        // The centre tap must be this object too: at the object's silhouette seen from the
        // light, the back point is not reliable.
        if (wsum < 1e-3 || !centre_ok || uvb_w <= 0.0) {
            continue;
        }
        float m = light_distance(i, world) - sum / wsum;
        if (m <= 0.0) {
            continue;
        }
        nb = normalize(nb);
        // Thickness across the part: along the light ray, projected onto the back normal where
        // the front and back faces are opposite.
        float d = m * mix(1.0, abs(dot(nb, l)), clamp(-dot(n_front, nb), 0.0, 1.0));
        // Where the light grazes the back surface, the TSM's depth and UV change fast from
        // texel to texel: fade the term out there instead of showing the texels.
        float graze = smoothstep(0.05, 0.3, abs(dot(nb, l))) * smoothstep(0.2, 0.6, m) * away;
        if (d < best_d && graze > 0.0) {
            best_d = d;
            best_uv = uvb / uvb_w;
            best_graze = graze;
        }
    }
    return best_d < 1e29;
}

#endif
