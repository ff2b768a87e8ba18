#version 450
// Level 0 of a light's sample hierarchy: one node per light-view texel of a subsurface object,
// flux = irradiance x texel area (Shah et al. 2009's irradiance samples).
layout(local_size_x = 8, local_size_y = 8) in;
#include "splat.glsl"
layout(set = 0, binding = 0) uniform sampler2D tsm_position;
layout(set = 0, binding = 1) uniform sampler2D tsm_uv_object;
layout(set = 0, binding = 2) uniform sampler2D tsm_normal;
layout(set = 0, binding = 3) uniform sampler2D tsm_flux;
layout(set = 0, binding = 4, std430) writeonly buffer Nodes {
    Node nodes[];
};
layout(push_constant) uniform Push {
    uint size;    // map size (texels)
} pc;

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.size || p.y >= pc.size) {
        return;
    }
    ivec2 q = ivec2(p);
    vec4 uo = texelFetch(tsm_uv_object, q, 0);
    vec4 f = texelFetch(tsm_flux, q, 0);
    Node n;
    if (uo.z < 0.5 || f.a <= 0.0) {
        n.pos_area = vec4(0.0);
        n.flux_m2 = vec4(0.0);
        n.normal_r = vec4(0.0);
        n.info = vec4(-1.0, 1e30, 0.0, 1.0);
        n.spacing = vec4(0.0);
    } else {
        float density = luminance(f.rgb) / f.a;
        n.pos_area = vec4(texelFetch(tsm_position, q, 0).xyz, f.a);
        // A texel's samples spread over its footprint: a square of area a has a mean squared
        // distance a / 6 to its centre, its corners lie sqrt(a / 2) away.
        n.flux_m2 = vec4(f.rgb, f.a / 6.0);
        vec4 nc = texelFetch(tsm_normal, q, 0);
        n.normal_r = vec4(normalize(nc.xyz), sqrt(0.5 * f.a));
        // The samples lie a texel's cross-section apart across the light and that over the
        // cosine along its slant: the longer spacing squared is area / cosine.
        n.spacing = vec4(f.a / max(nc.w, 0.1), 0.0, 0.0, 0.0);
        n.info = vec4(uo.z - 1.0, density, density, 1.0);
    }
    nodes[p.y * pc.size + p.x] = n;
}
