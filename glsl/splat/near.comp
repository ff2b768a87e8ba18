#version 450
// Hierarchical splatting's near field. A Gaussian about as narrow as a pixel would need a splat
// per pixel-sized cluster, so those Gaussians would set splat-hier's splat count while moving
// light by a pixel or two. Their share (near_share) is gathered here instead, from the
// irradiance that entered the pixels around each pixel (entry.frag): per Gaussian k, the
// normalised sum over the pixels j of the same object within its reach of E_j A_j G_k(|x_j - x|)
// (A_j: the surface area pixel j covers, so that a slanted pixel counts for the surface it
// stands for, as a light-view sample's flux does; on skin, against texture-space diffusion's
// reference path, 1.74 % in relative RMSE with it and 1.90 % with every pixel counted alike),
// with the 3D distance between the pixels' surface points and the variance widened to the pixel
// footprint as splat.frag widens it. On a plane that is what the splats add up to (their areas
// times G_k sum to one), and normalising keeps it so where the pixels sample the Gaussian
// sparsely (slanted surfaces) or a silhouette cuts it; neighbours across a depth edge or on
// another object weigh nothing. Light entering on a face the camera does not see (the back of a
// thin part lit from behind) is not here: the cut splats those samples' near share from their
// leaves (cut.comp `unseen_within_reach`).
//
// Separably, in two passes: HORIZONTAL (near_h.comp) sums E A G_k and A G_k along the row into
// one target per Gaussian, this pass sums those down the column and divides. Exact where the
// screen's axes fall on orthogonal directions of the surface (a 2D Gaussian is the product of
// two 1D ones); elsewhere the kernel's shape is off by the axes' skew, not its energy.
layout(local_size_x = 8, local_size_y = 8) in;
#include "frame.glsl"
#include "splat.glsl"
layout(set = 0, binding = 1) uniform sampler2D gbuffer;  // xyz: position (mm), w: object + 1
layout(set = 0, binding = 3, std430) readonly buffer Materials {
    TsdParams materials[];
};
#ifdef HORIZONTAL
// rgb: entering irradiance (W mm^-2) times a, a: the pixel's surface area over a camera-facing
// pixel's
layout(set = 0, binding = 2) uniform sampler2D entry;
// Per near Gaussian k: rgb: the row's sum of E A g_k; a: of A g_k.
layout(set = 0, binding = 4, rgba16f) uniform writeonly image2D part0;
layout(set = 0, binding = 5, rgba16f) uniform writeonly image2D part1;
layout(set = 0, binding = 6, rgba16f) uniform writeonly image2D part2;
layout(set = 0, binding = 7, rgba16f) uniform writeonly image2D part3;
layout(set = 0, binding = 8, rgba16f) uniform writeonly image2D part4;
layout(set = 0, binding = 9, rgba16f) uniform writeonly image2D part5;
#else
layout(set = 0, binding = 2) uniform sampler2D part0;
layout(set = 0, binding = 5) uniform sampler2D part1;
layout(set = 0, binding = 6) uniform sampler2D part2;
layout(set = 0, binding = 7) uniform sampler2D part3;
layout(set = 0, binding = 8) uniform sampler2D part4;
layout(set = 0, binding = 9) uniform sampler2D part5;
layout(set = 0, binding = 4, rgba32f) uniform writeonly image2D near;  // rgb: exitance (W mm^-2)
#endif
layout(push_constant) uniform Push {
    float cutoff;     // a Gaussian's reach ends where it falls below this fraction of its peak
    int max_radius;   // in pixels
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = textureSize(gbuffer, 0);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    vec4 g = texelFetch(gbuffer, p, 0);
    vec4 acc[NEAR_GAUSSIANS];
    float share[NEAR_GAUSSIANS];
    float inv2v[NEAR_GAUSSIANS];
    int reach[NEAR_GAUSSIANS];  // in pixels
    for (int k = 0; k < NEAR_GAUSSIANS; k++) {
        acc[k] = vec4(0.0);
        share[k] = 0.0;
        inv2v[k] = 0.0;
        reach[k] = 0;
    }
    TsdParams m;
    bool any = false;
    if (g.w >= 0.5) {
        m = materials[uint(g.w - 0.5)];
        float spx = frame.ambient.w * distance(frame.camera_position.xyz, g.xyz);
        float vpx = 0.25 * spx * spx;
        float vmax = 0.0;
        for (int k = 0; k < min(int(m.params.x), NEAR_GAUSSIANS); k++) {
            share[k] = near_share(k, sqrt(m.weights[k].a), spx);
            if (share[k] > 0.0) {
                float v = max(m.weights[k].a, vpx);
                inv2v[k] = 0.5 / v;
                reach[k] = min(int(ceil(sqrt(2.0 * v * log(1.0 / pc.cutoff)) / spx)), pc.max_radius);
                vmax = max(vmax, v);
                any = true;
            }
        }
        if (any) {
#ifdef HORIZONTAL
            // Along the row: each pixel's irradiance and position are fetched once for all the
            // Gaussians.
            int r = min(int(ceil(sqrt(2.0 * vmax * log(1.0 / pc.cutoff)) / spx)), pc.max_radius);
            for (int i = -r; i <= r; i++) {
                ivec2 q = p + ivec2(i, 0);
                if (q.x < 0 || q.x >= size.x) {
                    continue;
                }
                vec4 gq = texelFetch(gbuffer, q, 0);
                if (abs(gq.w - g.w) > 0.25) {
                    continue;
                }
                vec3 d = gq.xyz - g.xyz;
                float d2 = dot(d, d);
                vec4 e = texelFetch(entry, q, 0);
                float gk = 0.0;
                for (int k = 0; k < NEAR_GAUSSIANS; k++) {
                    if (share[k] <= 0.0) {
                        continue;
                    }
                    // Gaussians at the pixel-footprint floor are the same Gaussian.
                    if (k == 0 || inv2v[k] != inv2v[k - 1]) {
                        gk = exp(-d2 * inv2v[k]);
                    }
                    acc[k] += gk * e;
                }
            }
#else
            // Down the column, each Gaussian over its own reach from its own part (a texture
            // named by a constant, not chosen per tap).
#define GATHER(K, PART)                                                         \
            if (share[K] > 0.0) {                                               \
                for (int i = -reach[K]; i <= reach[K]; i++) {                   \
                    ivec2 q = p + ivec2(0, i);                                  \
                    if (q.y < 0 || q.y >= size.y) {                             \
                        continue;                                               \
                    }                                                           \
                    vec4 gq = texelFetch(gbuffer, q, 0);                        \
                    if (abs(gq.w - g.w) > 0.25) {                               \
                        continue;                                               \
                    }                                                           \
                    vec3 d = gq.xyz - g.xyz;                                    \
                    acc[K] += exp(-dot(d, d) * inv2v[K]) * texelFetch(PART, q, 0); \
                }                                                               \
            }
            GATHER(0, part0)
            GATHER(1, part1)
            GATHER(2, part2)
            GATHER(3, part3)
            GATHER(4, part4)
            GATHER(5, part5)
#endif
        }
    }
#ifdef HORIZONTAL
    imageStore(part0, p, acc[0]);
    imageStore(part1, p, acc[1]);
    imageStore(part2, p, acc[2]);
    imageStore(part3, p, acc[3]);
    imageStore(part4, p, acc[4]);
    imageStore(part5, p, acc[5]);
#else
    vec3 result = vec3(0.0);
    if (any) {
        for (int k = 0; k < NEAR_GAUSSIANS; k++) {
            if (share[k] > 0.0 && acc[k].a > 0.0) {
                result += share[k] * m.weights[k].rgb * acc[k].rgb / acc[k].a;
            }
        }
    }
    imageStore(near, p, vec4(result, 0.0));
#endif
}
