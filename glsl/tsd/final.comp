#version 450
// The final pass of the optimised texture-space diffusion, in texture space, over the tiles the
// camera sees: each texel's exitance sum_i w_i blur_i, which the surface pass then reads with one
// bilinear fetch. Narrow Gaussians (plan.rs) are 3x3 kernels [a, 1 - 2a, a] x [b, 1 - 2b, b] of
// the irradiance map with a, b = v_i / (2 texel_u,v^2) (their exact variance); the others are
// the chain's levels, upsampled bilinearly at this texel (the chain subtracted what that adds).
// Seams: as the reference final pass (surface.frag, TSD): where a level's footprint would
// reach another chart, the widest narrower level that fits stands in, weights unchanged.
// TSM (final_tsm.comp): plus the light through thin parts (d'Eon et al. 2007, in texture
// space): sum_i t_i exp(-d^2 / 2 v_i) blur_i(uv_back), with d the thickness from the irradiance
// pass (irradiance.comp) filtered over the 3x3 texels with a back point, and uv_back and the
// weight that lets light through from that pass, each level less w_i Q(uv_mm / sigma_i), what
// the blurred level already carries where the back point is near in UV space (blur_beyond in
// tsd.glsl), as the reference does per pixel (glsl/surface.frag transmitted_exitance).
// Every level is indexed by a constant (the STEP macros), which the samplers need to be fast.
layout(local_size_x = 8, local_size_y = 8) in;
#include "tsd.glsl"

layout(set = 0, binding = 0) uniform sampler2D irradiance;  // the dilated irradiance map
layout(set = 0, binding = 1) uniform sampler2D levels[MAX_GAUSSIANS];  // blurred levels (others: unused)
layout(set = 0, binding = 2) uniform sampler2D stretch;  // mm per texel at the largest resolution
layout(set = 0, binding = 3) uniform usampler2D foreign_distance;
// A uniform block, and no value of it decides a branch: lavapipe (Mesa 22.3) inlines the uniform
// values that branches read into compute shaders and kept a new variant of this one every frame
// (about 600 KiB of host memory per frame; tests/soak.rs). As a storage buffer, each of the
// weights' loads was a per-invocation gather there: 60 % of this pass on skin.toml.
layout(set = 0, binding = 4, std140) uniform TsdBlock {
    TsdParams tsd;
};
layout(set = 0, binding = 5, rgba16f) uniform writeonly image2D dst;
layout(set = 0, binding = 6, std430) readonly buffer Tiles {
    uint tiles[];
};
#ifdef TSM
layout(set = 0, binding = 7) uniform sampler2D back;  // uv_back, weight, coverage (dilated)
#endif
// Specialisation constants (passes.rs, FastPipelines::final_for): the branches on them fold
// away, where lavapipe would run both sides of a branch on a push constant. They are read
// through variables, so that no specialisation-constant expression reaches the SPIR-V (the
// reflection in src/vk cannot evaluate those); the driver folds them all the same.
layout(constant_id = 0) const int LEVELS = MAX_GAUSSIANS;  // the set's Gaussian count
layout(constant_id = 1) const uint NARROW_MASK = 0u;       // bit i: Gaussian i is narrow (a prefix)
layout(push_constant) uniform Push {
    uint tile_offset;
    float class_scale;     // this class's texel / largest-resolution texel
    float uniform_mm_per_texel;  // > 0: instead of the stretch map (no stretch correction)
} pc;

bool is_narrow(int i) {
    uint mask = NARROW_MASK;
    return ((mask >> uint(i)) & 1u) != 0u;
}

void main() {
    uint tile = tiles[pc.tile_offset + gl_WorkGroupID.x];
    ivec2 p = ivec2(tile & 0xffffu, tile >> 16) * 8 + ivec2(gl_LocalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    vec2 t = (vec2(p) + 0.5) / vec2(size);
    vec2 s = pc.uniform_mm_per_texel > 0.0 ? vec2(pc.uniform_mm_per_texel) : texture(stretch, t).xy;
    vec2 texel_mm = max(s * pc.class_scale, vec2(1e-6));
    float mm_per_texel = max(texel_mm.x, texel_mm.y);
    // The 3x3 neighbourhood for the narrow levels, as three rows of three.
    vec4 r0[3];
    vec4 r1[3];
    vec4 r2[3];
    if (is_narrow(0)) {  // narrow levels are a prefix
        for (int x = 0; x < 3; x++) {
            r0[x] = texelFetch(irradiance, clamp(p + ivec2(x - 1, -1), ivec2(0), size - 1), 0);
            r1[x] = texelFetch(irradiance, clamp(p + ivec2(x - 1, 0), ivec2(0), size - 1), 0);
            r2[x] = texelFetch(irradiance, clamp(p + ivec2(x - 1, 1), ivec2(0), size - 1), 0);
        }
    }
    float safe = float(texelFetch(foreign_distance, p, 0).r);
    int k = LEVELS;
    vec4 lv[MAX_GAUSSIANS];
#define LEVEL(i)                                                                                   \
    if (i < k) {                                                                                   \
        if (is_narrow(i)) {                                                                        \
            vec2 a = clamp(tsd.weights[i].a / (2.0 * texel_mm * texel_mm), vec2(0.0), vec2(0.4));  \
            vec4 row0 = a.x * (r0[0] + r0[2]) + (1.0 - 2.0 * a.x) * r0[1];                         \
            vec4 row1 = a.x * (r1[0] + r1[2]) + (1.0 - 2.0 * a.x) * r1[1];                         \
            vec4 row2 = a.x * (r2[0] + r2[2]) + (1.0 - 2.0 * a.x) * r2[1];                         \
            lv[i] = a.y * (row0 + row2) + (1.0 - 2.0 * a.y) * row1;                                \
        } else {                                                                                   \
            lv[i] = texture(levels[i], t);                                                         \
        }                                                                                          \
    }
    LEVEL(0) LEVEL(1) LEVEL(2) LEVEL(3) LEVEL(4) LEVEL(5) LEVEL(6) LEVEL(7)
    vec3 c = lv[0].rgb;
    vec3 exitance = tsd.weights[0].rgb * c;
    float reach_prev = 2.0 * sqrt(tsd.weights[0].a) / mm_per_texel;
#define STEP(i)                                                                                    \
    if (i < k) {                                                                                   \
        float reach = 2.0 * sqrt(tsd.weights[i].a) / mm_per_texel;                                 \
        float f = clamp((safe - reach_prev) / max(reach - reach_prev, 1e-3), 0.0, 1.0);            \
        c = mix(c, lv[i].rgb, f);                                                                  \
        exitance += tsd.weights[i].rgb * c;                                                        \
        reach_prev = reach;                                                                        \
    }
    STEP(1) STEP(2) STEP(3) STEP(4) STEP(5) STEP(6) STEP(7)
#ifdef TSM
#define THICK_R 1
    vec4 b = texelFetch(back, p, 0);
    if (b.z > 0.0) {
        // The thickness filtered over the 3x3 texels around this one that have a back point on
        // the same part (within 2 mm, as the reference's light-view filter): texels without
        // one, or across a depth step, would pull the rim of a thin part towards opaque.
        float dsum = 0.0;
        float dw = 0.0;
        for (int y = -THICK_R; y <= THICK_R; y++) {
            for (int x = -THICK_R; x <= THICK_R; x++) {
                vec4 bq = texelFetch(back, clamp(p + ivec2(x, y), ivec2(0), size - 1), 0);
                if (bq.z <= 0.0 || abs(bq.w - b.w) > 2.0) {
                    continue;
                }
                float w = exp(-0.5 * float(x * x + y * y));
                dsum += w * bq.w;
                dw += w;
            }
        }
        float d = max(dsum / max(dw, 1e-6), tsd.params.w);
        float uv_mm = length((b.xy - t) * vec2(size)) * mm_per_texel;
        vec3 through = vec3(0.0);
        vec3 e0 = texture(irradiance, b.xy).rgb;
#define THROUGH(i)                                                                                 \
        if (i < k) {                                                                               \
            float v = tsd.weights[i].a;                                                            \
            vec3 e = is_narrow(i) ? e0 : texture(levels[i], b.xy).rgb;                             \
            vec3 across = tsd.transmit[i].rgb * exp(-d * d / (2.0 * v));                           \
            vec3 along = tsd.weights[i].rgb * blur_beyond(uv_mm, sqrt(v));                         \
            through += max(across - along, vec3(0.0)) * e;                                         \
        }
        THROUGH(0) THROUGH(1) THROUGH(2) THROUGH(3) THROUGH(4) THROUGH(5) THROUGH(6) THROUGH(7)
        exitance += through * b.z;
    }
#endif
    imageStore(dst, p, vec4(exitance, 1.0));
}
