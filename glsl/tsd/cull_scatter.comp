#version 450
// Marks the cells of one object's visibility grid (CELL_TEXELS^2 texels of its largest map
// each) that the camera sees, from the visibility pre-pass: those under each pixel's map
// footprint (the camera passes' pixels between this pass's land there).
// TSM (cull_scatter_tsm.comp, a pass of its own after this one): the cells of the back points
// that the translucency term reads for the seen points (the light-facing surface behind them in
// each light's translucent shadow map), with the front pixel's footprint standing in for the
// back's. It runs on 2x2 blocks of pre-pass pixels, one pixel of the block on the object
// standing for it: on lavapipe a branch costs about as much where every invocation skips it,
// and over every pixel this part took three times the front's (skin.toml, 1280x720: 43 of the
// scatter's 54 ms, 16 ms on the blocks).
layout(local_size_x = 8, local_size_y = 8) in;
#ifdef TSM
#define LIGHT_COUNT_CONSTANT
#include "frame.glsl"
#include "tsm.glsl"
layout(set = 0, binding = 3) uniform sampler2D gbuffer_world;
layout(set = 0, binding = 4) uniform usampler2D tsm_geometry[MAX_LIGHTS];
#endif
layout(set = 0, binding = 1) uniform sampler2D gbuffer_map;
layout(set = 0, binding = 5) uniform sampler2D gbuffer_footprint;
layout(set = 0, binding = 2, r32ui) uniform writeonly uimage2D cells;
layout(push_constant) uniform Push {
    uint object;
    float sigma_max;  // the widest Gaussian (mm)
} pc;

// The cells under the parallelogram t + a dx + b dy (a, b in [-1, 1]) that the pre-pass pixel
// and half of each neighbour span (the camera passes' pixels up to a pre-pass pixel away, e.g.
// along a silhouette, land there), sampled at most a cell apart along each edge (up to
// MAX_STEPS steps: longer edges are derivatives across a UV seam or a silhouette, not surface
// the pixel shows).
const int MAX_STEPS = 6;
void mark_footprint(vec2 t, vec2 dx, vec2 dy) {
    ivec2 g = imageSize(cells);
    vec2 gf = vec2(g);
    int nx = clamp(int(ceil(2.0 * length(dx * gf))), 1, MAX_STEPS);
    int ny = clamp(int(ceil(2.0 * length(dy * gf))), 1, MAX_STEPS);
    for (int j = 0; j <= ny; j++) {
        for (int i = 0; i <= nx; i++) {
            vec2 q = t + (2.0 * float(i) / float(nx) - 1.0) * dx + (2.0 * float(j) / float(ny) - 1.0) * dy;
            imageStore(cells, clamp(ivec2(q * gf), ivec2(0), g - 1), uvec4(1u));
        }
    }
}

#ifndef TSM
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = textureSize(gbuffer_map, 0);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    vec4 g = texelFetch(gbuffer_map, p, 0);
    if (uint(g.z + 0.5) != pc.object + 1u) {
        return;
    }
    vec4 fp = texelFetch(gbuffer_footprint, p, 0);
    mark_footprint(g.xy, fp.xy, fp.zw);
}
#else
void main() {
    ivec2 size = textureSize(gbuffer_map, 0);
    ivec2 p = ivec2(-1);
    for (int j = 0; j < 4; j++) {
        ivec2 q = 2 * ivec2(gl_GlobalInvocationID.xy) + ivec2(j & 1, j >> 1);
        if (p.x < 0 && q.x < size.x && q.y < size.y && uint(texelFetch(gbuffer_map, q, 0).z + 0.5) == pc.object + 1u) {
            p = q;
        }
    }
    if (p.x < 0) {
        return;
    }
    // The footprint spans a pixel round p along each axis, and the blocks are two pixels
    // apart: where the back points follow the front's map linearly, the blocks' footprints
    // tile what every pixel's would cover (on the skin and marble scenes the images are the
    // same as with every pixel's back point marked).
    vec4 fp = texelFetch(gbuffer_footprint, p, 0);
    vec3 world = texelFetch(gbuffer_world, p, 0).xyz;
    int count = light_count();
    for (int i = 0; i < count; i++) {
        if (frame.lights[i].shadow_params.w < 0.5) {
            continue;
        }
        vec2 uv_l;
        if (!tsm_project(i, world, uv_l)) {
            continue;
        }
        ivec2 s = textureSize(tsm_geometry[i], 0);
        ivec2 c = clamp(ivec2(uv_l * vec2(s)), ivec2(0), s - 1);
        uvec4 g = texelFetch(tsm_geometry[i], c, 0);
        if (tsm_geometry_object(g) != pc.object + 1u) {
            continue;
        }
        // Not where the part is too thick for any light through (the translucency term skips
        // those too: tsm.glsl, TSM_OPAQUE_SIGMAS).
        float m_c = light_distance(i, world) - tsm_geometry_distance(g);
        if (m_c - 2.0 <= TSM_OPAQUE_SIGMAS * pc.sigma_max) {
            mark_footprint(tsm_geometry_uv(g), fp.xy, fp.zw);
        }
    }
}
#endif
