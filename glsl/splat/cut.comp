#version 450
// Cut selection (hierarchical splatting): every node of a light's hierarchy decides, per
// Gaussian k of its material, how much of its flux it splats itself. A node is acceptable for
// Gaussian k when its bounding radius is small against the Gaussian's width (or the pixel
// footprint, whichever is wider), its normals are coherent and its flux density is even; the
// acceptance s_k is a smooth function of monotone quantities, so a parent is never more
// acceptable than its children. The node splats weight s_k(node) - s_k(parent): along every
// chain from a sample to the root these sum to s_k(leaf) = 1, so each sample's energy is counted
// exactly once per Gaussian, and a cut that moves as the light moves blends instead of popping.
// Gaussians wide against the low-resolution target's pixels go into the low-resolution splats.
// With the near field, the Gaussians up to a few pixels wide (near_share) are gathered per pixel
// instead (near.comp), except from the leaves the camera does not see; the cut splats the rest.
// Flat splatting (Shah et al.) is the same with every leaf taking every Gaussian.
layout(local_size_x = 64) in;
#include "frame.glsl"
#include "splat.glsl"
layout(set = 0, binding = 1, std430) readonly buffer Nodes {
    Node nodes[];
};
layout(set = 0, binding = 2, std430) readonly buffer Materials {
    TsdParams materials[];
};
layout(set = 0, binding = 3, std430) buffer FullArgs {
    SplatArgs full_args;
};
layout(set = 0, binding = 4, std430) writeonly buffer FullSplats {
    Splat full_splats[];
};
layout(set = 0, binding = 5, std430) buffer LowArgs {
    SplatArgs low_args;
};
layout(set = 0, binding = 6, std430) writeonly buffer LowSplats {
    Splat low_splats[];
};
// The camera's G-buffer (xyz: position, mm; w: object + 1), with the near field: what it gathers.
layout(set = 0, binding = 7) uniform sampler2D gbuffer;
layout(push_constant) uniform Push {
    uint levels;          // 1 for flat splatting
    uint size0;           // level 0 size (nodes per side)
    uint capacity;        // of each splat buffer
    float threshold;      // the cluster threshold (0: leaves only)
    float low_factor;     // low-resolution target's pixel size, in full-resolution pixels (0: none)
    float low_sigma;      // a Gaussian goes low-resolution when its sigma spans this many low pixels
    uint flat_splats;     // 1: every leaf splats every Gaussian at full resolution
    uint hard_cut;        // 1: acceptance is 0 or 1 (for showing what the blending does)
    uint near;            // 1: the narrow Gaussians are gathered in the near field (near.comp)
    float cutoff;         // a Gaussian's splat ends where it falls below this fraction of its peak
    uint cull;            // 1: splats whose reach lies outside the view are not drawn
    float spacing_scale;  // of the spacing floor and the leaves' texel spread: 1, or 1 / N^2 for
                          // one of N x N offset grids averaged into one render
                          // (SplatSettings::spacing_divisor)
} pc;

float soft(float e0, float e1, float x) {
    return pc.hard_cut != 0u ? step(0.5 * (e0 + e1), x) : smoothstep(e0, e1, x);
}

uint level_offset(uint l) {
    uint o = 0u;
    for (uint i = 0u; i < l; i++) {
        uint s = pc.size0 >> i;
        o += s * s;
    }
    return o;
}

// Whether the near field cannot gather a sample's light and its near Gaussians must be splatted:
// the near field gathers from the surface the camera sees, so a sample on a face turned away
// from the camera (the back of an ear lit from behind) is splatted from its leaf if the surface
// of its object seen along its line of sight lies within `reach` of it (thin parts). Light
// entering deeper behind the seen surface reaches nothing the near field's Gaussians could
// carry it to.
bool unseen_within_reach(Node n, float reach) {
    vec3 p = n.pos_area.xyz;
    vec4 c = frame.view_proj * vec4(p, 1.0);
    if (c.w <= 0.0) {
        return false;
    }
    vec2 ndc = c.xy / c.w;
    if (any(greaterThan(abs(ndc), vec2(1.0)))) {
        return false;
    }
    ivec2 size = textureSize(gbuffer, 0);
    ivec2 q = clamp(ivec2((ndc * 0.5 + 0.5) * vec2(size)), ivec2(0), size - 1);
    vec4 g = texelFetch(gbuffer, q, 0);
    if (abs(g.w - 1.0 - n.info.x) > 0.25) {
        return false;
    }
    // Seen: facing the camera and not behind the seen surface by more than a few pixels (the
    // sample and the pixel's point lie a footprint apart on a slanted surface).
    vec3 cam = frame.camera_position.xyz;
    float spx = frame.ambient.w * max(c.w, 1.0);
    float facing = dot(n.normal_r.xyz, normalize(cam - p));
    bool seen = facing > 0.0 && distance(cam, p) - distance(cam, g.xyz) <= 3.0 * spx + 2.0 * n.normal_r.w;
    // A face turned clearly away (the back of a thin part), not one grazing the line of sight:
    // that lies just around a silhouette, where the near field's normalisation already
    // extrapolates the seen side.
    return !seen && facing < -0.25 && distance(g.xyz, p) <= reach;
}

// Acceptance of node n for Gaussian of variance v.
float accept(Node n, float v) {
    if (n.info.x < 0.0 || n.pos_area.w <= 0.0) {
        return 0.0;
    }
    // A lower bound on the node's distance from the camera, monotone up the tree.
    float depth = max(distance(frame.camera_position.xyz, n.pos_area.xyz) - n.normal_r.w, 1.0);
    float spx = frame.ambient.w * depth;
    // A node may be as large against the Gaussian as the threshold allows, where the Gaussian is
    // taken as at least a pixel wide: at threshold 1 samples closer than a pixel merge freely
    // (the splat's moment-matched spread stays below the pixel-footprint widening, so the image
    // does not change), and a larger threshold lets the narrow Gaussians' clusters grow to a few
    // pixels as it lets the wide ones' grow against their width. Without the pixel scaling the
    // narrow Gaussians pin the cut to pixel-sized nodes at every threshold, and they set the
    // splat count.
    float ratio = n.normal_r.w * n.normal_r.w / max(pc.threshold * max(v, spx * spx), 1e-12);
    float s_geo = 1.0 - soft(0.5, 1.0, ratio);
    // Normals within about 25 sqrt(threshold) degrees of their mean (folds, two sides of an ear:
    // not one cluster; normal-mapped detail is), and no shadow edge: the flux density range
    // (max - min) / (max + min) below 0.6 sqrt(threshold) (a texture's albedo^mix varies less;
    // smoother variation is what the clusters' flux-weighted moments carry).
    float t = sqrt(pc.threshold);
    float s_coh = soft(cos(min(radians(40.0) * t, 1.5)), cos(min(radians(25.0) * t, 1.4)), n.info.w);
    float range = (n.info.z - n.info.y) / max(n.info.z + n.info.y, 1e-30);
    float s_irr = 1.0 - soft(0.6 * t, 0.9 * t, range);
    return s_geo * s_coh * s_irr;
}

void emit(bool low, uint level, Node n, float extra_var, float w[MAX_GAUSSIANS]) {
    Splat s;
    s.pos_var = vec4(n.pos_area.xyz, extra_var);
    s.flux_obj = vec4(n.flux_m2.rgb, n.info.x);
    s.weights0 = vec4(w[0], w[1], w[2], w[3]);
    s.weights1 = vec4(w[4], w[5], w[6], w[7]);
    s.misc = vec4(0.35 * pc.spacing_scale * n.spacing.x, 0.0, 0.0, 0.0);
    if (low) {
        uint i = atomicAdd(low_args.instance_count, 1u);
        atomicAdd(low_args.per_level[min(level, 15u)], 1u);
        if (i < pc.capacity) {
            low_splats[i] = s;
        }
    } else {
        uint i = atomicAdd(full_args.instance_count, 1u);
        atomicAdd(full_args.per_level[min(level, 15u)], 1u);
        if (i < pc.capacity) {
            full_splats[i] = s;
        }
    }
}

void main() {
    uint id = gl_GlobalInvocationID.x;
    uint level = 0u;
    uint start = 0u;
    uint size = pc.size0;
    while (level < pc.levels && id >= start + size * size) {
        start += size * size;
        size >>= 1;
        level++;
    }
    if (level >= pc.levels) {
        return;
    }
    uint local = id - start;
    uint x = local % size;
    uint y = local / size;
    Node n = nodes[start + local];
    if (n.pos_area.w <= 0.0 || n.info.x < 0.0 && level == 0u) {
        return;
    }
    TsdParams m = materials[uint(max(n.info.x, 0.0))];
    int count = int(m.params.x);
    bool has_parent = level + 1u < pc.levels;
    Node parent;
    if (has_parent) {
        parent = nodes[level_offset(level + 1u) + (y / 2u) * (size / 2u) + x / 2u];
    }
    // A leaf spreads over its texel (leaves.comp: a / 6 of mean squared distance, a / 12 per
    // axis); one of N x N offset grids spreads over the finer union grid's texel.
    float extra_var = 0.5 * n.flux_m2.a * (level == 0u ? pc.spacing_scale : 1.0);
    float depth = max(distance(frame.camera_position.xyz, n.pos_area.xyz), 1.0);
    float low_spx = frame.ambient.w * depth * pc.low_factor;
    float wf[MAX_GAUSSIANS];
    float wl[MAX_GAUSSIANS];
    bool any_f = false;
    bool any_l = false;
    // Leaves the near field cannot gather splat their near share themselves (the widest near
    // Gaussian's reach, with the pixel footprint).
    bool splat_near = false;
    if (pc.near != 0u && level == 0u) {
        float spx = frame.ambient.w * depth;
        float vnear = 0.0;
        for (int k = 0; k < count; k++) {
            if (near_share(k, sqrt(m.weights[k].a), spx) > 0.0) {
                vnear = max(vnear, m.weights[k].a);
            }
        }
        splat_near = vnear > 0.0 && unseen_within_reach(n, splat_reach(max(vnear, 0.25 * spx * spx), pc.cutoff, spx));
    }
    for (int k = 0; k < MAX_GAUSSIANS; k++) {
        wf[k] = 0.0;
        wl[k] = 0.0;
        if (k >= count) {
            continue;
        }
        float v = m.weights[k].a;
        float w;
        if (pc.flat_splats != 0u) {
            w = 1.0;
        } else {
            float s = level == 0u ? 1.0 : accept(n, v);
            float sp = has_parent ? accept(parent, v) : 0.0;
            w = max(s - sp, 0.0);
        }
        if (pc.near != 0u) {
            float ns = near_share(k, sqrt(v), frame.ambient.w * depth);
            w = w * (1.0 - ns) + (splat_near ? ns : 0.0);
        }
        if (w < 1e-4) {
            continue;
        }
        bool low = pc.flat_splats == 0u && pc.low_factor > 0.0 && sqrt(v + extra_var) >= pc.low_sigma * low_spx;
        if (low) {
            wl[k] = w;
            any_l = true;
        } else {
            wf[k] = w;
            any_f = true;
        }
    }
    // A splat whose reach lies outside the view adds to no pixel (the quad splat.vert would draw
    // is off screen): not drawing it changes nothing, and zoomed-in views draw only what they see.
    // The reach is splat.vert's, for the widest Gaussian the node splats and the coarser pixels.
    float vmax = 0.0;
    for (int k = 0; k < count; k++) {
        if (wf[k] > 0.0 || wl[k] > 0.0) {
            vmax = max(vmax, m.weights[k].a);
        }
    }
    vmax = max(vmax + extra_var, 0.35 * pc.spacing_scale * n.spacing.x);
    float reach = splat_quad_reach(vmax, pc.cutoff, frame.ambient.w * max(pc.low_factor, 1.0), depth);
    if (pc.cull != 0u && (any_f || any_l) && sphere_outside_view(n.pos_area.xyz, reach)) {
        return;
    }
    if (any_f) {
        emit(false, level, n, extra_var, wf);
    }
    if (any_l) {
        emit(true, level, n, extra_var, wl);
    }
}
