// Microfacet specular (GGX / Trowbridge-Reitz with height-correlated Smith G) and Fresnel.
#ifndef LUCENT_BRDF_GLSL
#define LUCENT_BRDF_GLSL

const float PI = 3.14159265358979;

// Unpolarised Fresnel reflectance from outside (index 1) into a medium of relative index eta.
// Exact, not Schlick's approximation: for eta 1.4 that is 19-23 % low at cos 0.5-0.6, where the
// highlights of back-lit scenes lie (scenes/compare/specular-ball.toml), and the boundary terms
// (sss.glsl) let in 1 - F of this same F.
float fresnel_dielectric(float cos_i, float eta) {
    float c = clamp(cos_i, 0.0, 1.0);
    float sin_t2 = (1.0 - c * c) / (eta * eta);
    float ct = sqrt(max(1.0 - sin_t2, 0.0));
    float rs = (c - eta * ct) / max(c + eta * ct, 1e-8);
    float rp = (eta * c - ct) / max(eta * c + ct, 1e-8);
    return 0.5 * (rs * rs + rp * rp);
}

// GGX normal distribution; alpha = roughness^2.
float ggx_d(float n_dot_h, float alpha) {
    float a2 = alpha * alpha;
    float d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * d * d);
}

// Height-correlated Smith visibility V = G / (4 N.L N.V).
float smith_v(float n_dot_l, float n_dot_v, float alpha) {
    float a2 = alpha * alpha;
    float gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    float gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    return 0.5 / max(gv + gl, 1e-6);
}

// Specular BRDF value times N.L for unit irradiance, for a boundary of relative index eta.
float specular_term(vec3 n, vec3 v, vec3 l, float roughness, float eta) {
    vec3 h = normalize(v + l);
    float n_dot_l = max(dot(n, l), 0.0);
    float n_dot_v = max(dot(n, v), 1e-4);
    float n_dot_h = max(dot(n, h), 0.0);
    float alpha = max(roughness * roughness, 1e-3);
    return ggx_d(n_dot_h, alpha) * smith_v(n_dot_l, n_dot_v, alpha) * fresnel_dielectric(dot(v, h), eta) * n_dot_l;
}

#endif
