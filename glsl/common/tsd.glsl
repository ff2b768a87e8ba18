// Texture-space diffusion: per-object sum-of-Gaussians parameters. Must match
// src/render/gpu_types.rs TsdUniforms (std140).
#ifndef LUCENT_TSD_GLSL
#define LUCENT_TSD_GLSL

#define MAX_GAUSSIANS 8

struct TsdParams {
    vec4 weights[MAX_GAUSSIANS];   // rgb: weight of Gaussian i (level i); a: variance (mm^2)
    vec4 transmit[MAX_GAUSSIANS];  // rgb: translucency weight t_i for exp(-d^2 / 2 v_i)
    vec4 params;                   // x: level count; y: pre-scatter albedo mix; z: map size;
                                   // w: thinnest thickness (mm) the transmit weights were fitted for
};

#endif
