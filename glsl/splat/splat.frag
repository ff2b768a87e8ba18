#version 450
// Adds a splat's exitance at the pixel: sum over its Gaussians k of weight_k w_k G(v_k', d)
// times the splat's flux, where d is the 3D distance from the splat to the pixel's surface point
// (so light through thin parts arrives with no extra term), v_k' its variance widened by the
// node's spread and, where narrower, by the pixel footprint (point samples a pixel apart then
// integrate the Gaussian correctly), cut below `cutoff` of its peak and renormalised for the cut.
// Only pixels of the splat's own object receive it.
#include "frame.glsl"
#include "splat.glsl"
layout(set = 0, binding = 3) uniform sampler2D gbuffer;  // xyz: position (mm), w: object + 1
layout(push_constant) uniform Push {
    float scale;       // this target's pixel size in camera-target pixels (1, or the low factor)
    float cutoff;
    float focal_y;
    float aspect;
    uint capacity;
    uint whole;        // 1: every quad covers the whole target (a check of the reach)
} pc;

// The splat, from splat.vert (which reads the storage buffers once per vertex).
layout(location = 0) flat in vec4 in_pos_obj;
layout(location = 1) flat in vec4 in_flux;
layout(location = 2) flat in int in_count;
layout(location = 3) flat in vec4 in_gauss[MAX_GAUSSIANS];
layout(location = 0) out vec4 out_exitance;

const float PI = 3.14159265358979;

void main() {
    vec4 g = texelFetch(gbuffer, ivec2(gl_FragCoord.xy), 0);
    if (g.w < 0.5 || abs(g.w - 1.0 - in_pos_obj.w) > 0.25) {
        discard;
    }
    vec3 d = g.xyz - in_pos_obj.xyz;
    float d2 = dot(d, d);
    float spx = (frame.ambient.w * pc.scale) * distance(frame.camera_position.xyz, g.xyz);
    float vpx = 0.25 * spx * spx;
    float cut = log(1.0 / pc.cutoff);
    vec3 r = vec3(0.0);
    for (int k = 0; k < in_count; k++) {
        vec4 gk = in_gauss[k];
        float v = max(gk.a, vpx);
        float e = d2 / (2.0 * v);
        if (e > cut) {
            continue;
        }
        r += gk.rgb * exp(-e) / (2.0 * PI * v * (1.0 - pc.cutoff));
    }
    out_exitance = vec4(r * in_flux.rgb, 0.0);
}
