// Splatting (Shah et al. 2009; hierarchical, Chen et al. 2012): shared definitions. Must match
// src/render/splat/mod.rs (std430).
#ifndef LUCENT_SPLAT_GLSL
#define LUCENT_SPLAT_GLSL

#include "tsd.glsl"

// A node of a light's sample hierarchy. Level 0 holds one light-view texel each; a node of level
// l >= 1 stands for its 2x2 children.
struct Node {
    vec4 pos_area;   // xyz: flux-weighted mean position (mm); w: total area (mm^2), 0 = empty
    vec4 flux_m2;    // rgb: total flux (W); a: flux-weighted mean squared distance to pos (mm^2)
    vec4 normal_r;   // xyz: area-weighted mean normal (length 1 = all aligned); w: bounding radius (mm)
    vec4 info;       // x: object index (-1: several objects), y, z: min, max flux density in the
                     // subtree (W mm^-2, luminance); w: min normal coherence in the subtree
    vec4 spacing;    // x: the square of the largest spacing between the samples it stands for (mm^2)
};

// One splat: a node drawn with some of its material's Gaussians.
struct Splat {
    vec4 pos_var;    // xyz: position (mm); w: extra variance (mm^2) for the node's spread
    vec4 flux_obj;   // rgb: flux (W); a: object index
    vec4 weights0;   // weight of Gaussian 0..3 (0: not in this splat)
    vec4 weights1;   // weight of Gaussian 4..7
    vec4 misc;       // x: variance floor (mm^2): samples `spacing` apart alias a narrower Gaussian,
                     // so it is widened to at least 0.35 spacing^2 along the longer spacing
                     // (Poisson summation: the sum over a grid of spacing s of G(v) is within
                     // exp(-2 pi^2 v / s^2) < 0.1 % of 1)
};

// Indirect draw arguments (VkDrawIndirectCommand) followed by the splat count the cut wanted
// (may exceed the capacity, which then drops splats: reported by lucent bench).
struct SplatArgs {
    uint vertex_count;
    uint instance_count;
    uint first_vertex;
    uint first_instance;
    uint per_level[16];  // splats emitted per hierarchy level (for lucent bench)
};

float splat_weight(Splat s, int k) {
    return k < 4 ? s.weights0[k] : s.weights1[k - 4];
}

// The share of Gaussian k of a material (of standard deviation sigma, mm) that hierarchical
// splatting gathers in its near field (near.comp) instead of splatting, where the pixel
// footprint is `spx` mm: all of it up to 4 pixels, none beyond 5, and only for the material's
// NEAR_GAUSSIANS narrowest (the near field's targets; the fits are sorted by width). Splatting
// such a Gaussian needs clusters no larger than a pixel, about one splat per lit pixel;
// gathered, it costs a few taps per pixel and no splat, and the clusters that splat the rest
// grow with the wider Gaussians.
const int NEAR_GAUSSIANS = 6;
const float NEAR_FULL_PIXELS = 4.0;
const float NEAR_NONE_PIXELS = 5.0;

float near_share(int k, float sigma, float spx) {
    return k < NEAR_GAUSSIANS ? 1.0 - smoothstep(NEAR_FULL_PIXELS * spx, NEAR_NONE_PIXELS * spx, sigma) : 0.0;
}

// A generous reach (mm) of Gaussians whose widest has variance vmax (mm^2): where they fall
// below `cutoff` of their peak, with a 25 % margin, plus the pixel footprint spx (mm). The cut's
// thin-part rule (`unseen_within_reach`) asks whether the seen surface lies within it of a
// sample; splat quads and view culling use the tight splat_quad_reach.
float splat_reach(float vmax, float cutoff, float spx) {
    return 1.25 * sqrt(2.0 * vmax * log(1.0 / cutoff)) + spx;
}

// The radius (mm) of the sphere around a splat at distance `dist` (mm) from the camera outside
// which splat.frag adds nothing: it drops Gaussian k at a pixel whose surface point lies more
// than sqrt(2 v log(1 / cutoff)) from the splat, with v the larger of v_k (at most vmax: the
// Gaussians' variances with the node's spread and the spacing floor) and the pixel-footprint
// floor 0.25 spx^2, where spx = mm_per_px times the point's distance from the camera, at most
// dist + the radius (solved for). Distance is 3D, so every pixel that gets any of the splat sees
// a point inside this sphere: splat.vert's quad covers the sphere's screen footprint (and the
// cut culls the splats whose sphere lies outside the view). The quads once took a 25 % margin
// on top, which drew about half again the fragments for nothing.
float splat_quad_reach(float vmax, float cutoff, float mm_per_px, float dist) {
    float c = sqrt(2.0 * log(1.0 / cutoff));
    float h = 0.5 * mm_per_px * c;  // the floor's reach per mm of distance
    return max(c * sqrt(vmax), h * dist / max(1.0 - h, 1e-3));
}

float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

#endif
