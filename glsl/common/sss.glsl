// Boundary terms of diffuse light through a smooth dielectric (exact Fresnel), shared by the
// baseline and every subsurface technique so they agree on energy. Lucent's profiles are per unit
// power that entered the medium and include its exit through the boundary (src/profiles), so:
// - entry: irradiance counts with the transmitted fraction 1 - s F (F at n.l, widened for the
//   boundary's roughness: sss_entry), times the medium's
//   gain at oblique incidence 1 + k (1 - cos_t) (cos_t: the refracted beam's cosine; k per
//   channel in the push constants' oblique.rgb, src/profiles/oblique.rs);
// - exit: by reciprocity the same shape, (1 - s F(n.v)) (1 + k (1 - cos_t(n.v))), normalised to
//   carry exactly the exitance M out: radiance M shape / (pi N), N = 1 - s F_mean + k (m1 - s m2)
//   with F_mean = 2 int F mu dmu (albedo.w), m1 = 2 int (1 - cos_t) mu dmu (closed form below)
//   and m2 = 2 int F (1 - cos_t) mu dmu (oblique.a), computed on the CPU for the material's eta.
//   s is the specular strength (0: no boundary at all).
// Needs brdf.glsl (fresnel_dielectric) and material.glsl (pc).
#ifndef LUCENT_SSS_GLSL
#define LUCENT_SSS_GLSL

// The boundary's shape at cosine c: the transmitted fraction 1 - s F(c_fresnel), times the
// medium's gain at oblique incidence 1 + k (1 - cos_t(c)), per channel.
vec3 sss_boundary(float c, float c_fresnel, float spec_scale) {
    float eta = pc.params.y;
    float cos_t = sqrt(max(1.0 - (1.0 - c * c) / (eta * eta), 0.0));
    return (1.0 - spec_scale * fresnel_dielectric(c_fresnel, eta)) * (1.0 + pc.oblique.rgb * (1.0 - cos_t));
}

// The rough boundary's entry (src/profiles/fresnel.rs, rough_entry_cosine, which also checks that
// these constants are its own).
const float ROUGH_ENTRY_SPREAD = 1.4;
const float ROUGH_ENTRY_MAX_ALPHA = 0.2;

// Fraction of a lamp's irradiance that enters the surface through the material's rough boundary
// (GGX alpha = roughness^2). A grazing beam sees the microfacets that face it, so more of it
// enters than the smooth Fresnel lets in: F is taken at sqrt(n.l^2 + (1.4 min(alpha, 0.2))^2),
// a fit of the visible normals' average. The medium's oblique gain keeps the mean surface's
// refraction. (The exit keeps the smooth shape: it is normalised to the exitance.)
vec3 sss_entry(float n_dot_l, float spec_scale, float roughness) {
    float c = clamp(n_dot_l, 0.0, 1.0);
    float a = ROUGH_ENTRY_SPREAD * min(roughness * roughness, ROUGH_ENTRY_MAX_ALPHA);
    return sss_boundary(c, min(sqrt(c * c + a * a), 1.0), spec_scale);
}

// Radiance per unit exitance leaving towards the viewer, times pi (1 for a Lambertian exit).
// By reciprocity its shape is the smooth boundary's entry, evaluated at n.v.
vec3 sss_exit(float n_dot_v, float spec_scale) {
    float eta = pc.params.y;
    float w0 = max(1.0 - 1.0 / (eta * eta), 0.0);
    float m1 = eta * eta * (1.0 / 3.0 - (w0 - 2.0 / 3.0 * w0 * sqrt(w0)));
    vec3 norm = vec3(1.0 - spec_scale * pc.albedo.w) + pc.oblique.rgb * (m1 - spec_scale * pc.oblique.a);
    float c = clamp(n_dot_v, 0.0, 1.0);
    return sss_boundary(c, c, spec_scale) / max(norm, vec3(1e-4));
}

#endif
