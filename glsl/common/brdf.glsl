// Microfacet specular (GGX / Trowbridge-Reitz with height-correlated Smith G) and Fresnel.
#ifndef LUCENT_BRDF_GLSL
#define LUCENT_BRDF_GLSL

const float PI = 3.14159265358979;

// Schlick's approximation with F0 from the index of refraction.
float fresnel_schlick(float cos_theta, float f0) {
    float m = clamp(1.0 - cos_theta, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * m2 * m2 * m;
}

float f0_from_eta(float eta) {
    float r = (eta - 1.0) / (eta + 1.0);
    return r * r;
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

// Specular BRDF value times N.L for unit irradiance.
float specular_term(vec3 n, vec3 v, vec3 l, float roughness, float f0) {
    vec3 h = normalize(v + l);
    float n_dot_l = max(dot(n, l), 0.0);
    float n_dot_v = max(dot(n, v), 1e-4);
    float n_dot_h = max(dot(n, h), 0.0);
    float alpha = max(roughness * roughness, 1e-3);
    return ggx_d(n_dot_h, alpha) * smith_v(n_dot_l, n_dot_v, alpha) * fresnel_schlick(max(dot(v, h), 0.0), f0) * n_dot_l;
}

#endif
