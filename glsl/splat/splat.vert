#version 450
// One screen-aligned quad per splat (two triangles, six vertices per instance), covering the
// screen footprint of the sphere around the splat's position within which its Gaussians exceed
// the cutoff fraction of their peak.
#include "frame.glsl"
#include "splat.glsl"
layout(set = 0, binding = 1, std430) readonly buffer Splats {
    Splat splats[];
};
layout(set = 0, binding = 2, std430) readonly buffer Materials {
    TsdParams materials[];
};
layout(push_constant) uniform Push {
    float scale;       // this target's pixel size in camera-target pixels (1, or the low factor)
    float cutoff;      // a Gaussian is cut where it falls below this fraction of its peak
    float focal_y;     // 1 / tan(fov_y / 2)
    float aspect;      // width / height
    uint capacity;
    uint whole;        // 1: every quad covers the whole target (a check of the reach)
} pc;

// What the fragments need of the splat, so that they load nothing from the storage buffers (on
// lavapipe each such load is a gather per fragment): its position and object, its flux, and its
// Gaussians in order, only those it draws (`out_count` of them).
layout(location = 0) flat out vec4 out_pos_obj;  // xyz: position (mm); w: object index
layout(location = 1) flat out vec4 out_flux;     // rgb: flux (W)
layout(location = 2) flat out int out_count;
layout(location = 3) flat out vec4 out_gauss[MAX_GAUSSIANS];  // rgb: splat weight x Gaussian weight;
                                                              // a: variance (mm^2) with the node's
                                                              // spread and the spacing floor

void main() {
    uint i = uint(gl_InstanceIndex);
    if (i >= pc.capacity) {
        // Outside the clip volume: no fragment reads the outputs.
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    Splat s = splats[i];
    TsdParams m = materials[uint(s.flux_obj.a)];
    out_pos_obj = vec4(s.pos_var.xyz, s.flux_obj.a);
    out_flux = vec4(s.flux_obj.rgb, 0.0);
    vec4 c = frame.view_proj * vec4(s.pos_var.xyz, 1.0);
    float vmax = 0.0;
    vec4 drawn[MAX_GAUSSIANS];
    int n = 0;
    for (int k = 0; k < int(m.params.x); k++) {
        float w = splat_weight(s, k);
        if (w > 0.0) {
            float v = max(m.weights[k].a + s.pos_var.w, s.misc.x);
            vmax = max(vmax, v);
            drawn[n] = vec4(w * m.weights[k].rgb, v);
            n++;
        }
    }
    out_count = n;
    for (int k = 0; k < MAX_GAUSSIANS; k++) {
        out_gauss[k] = k < n ? drawn[k] : vec4(0.0, 0.0, 0.0, 1.0);
    }
    float r = splat_quad_reach(vmax, pc.cutoff, frame.ambient.w * pc.scale, distance(frame.camera_position.xyz, s.pos_var.xyz));
    int corner = gl_VertexIndex % 6;
    vec2 q = vec2(corner == 1 || corner == 2 || corner == 4 ? 1.0 : -1.0, corner == 2 || corner == 4 || corner == 5 ? 1.0 : -1.0);
    if (c.w - r <= 1.0 || pc.whole != 0u) {
        // The sphere reaches the camera (or the check of the reach): cover the whole target.
        gl_Position = vec4(q, 0.5, 1.0);
        return;
    }
    // The sphere's screen footprint, per axis, between its tangent planes through the eye: with
    // u = a / z the tangent of the centre's angle off the view axis (a lateral, z = c.w depth),
    // the footprint spans (u z^2 -/+ r sqrt(z^2 (1 + u^2) - r^2)) / (z^2 - r^2) in tangent units.
    // Off the axis that is wider outwards than the on-axis r / (z - r). The low-resolution
    // G-buffer's points lie anywhere in their pixel's block of full-resolution pixels (and, for
    // odd sizes, drift by up to half a low-resolution pixel): the quad takes scale - 1 more
    // full-resolution pixels each side (frame.ambient.w: tangent units per pixel).
    vec2 f = vec2(pc.focal_y / pc.aspect, pc.focal_y);  // NDC per tangent unit
    vec2 u = (c.xy / c.w) / f;
    float z2 = c.w * c.w;
    float r2 = r * r;
    vec2 root = r * sqrt(z2 * (1.0 + u * u) - r2);
    float margin = (pc.scale - 1.0) * frame.ambient.w;
    vec2 lo = (u * z2 - root) / (z2 - r2) - margin;
    vec2 hi = (u * z2 + root) / (z2 - r2) + margin;
    gl_Position = vec4(mix(lo, hi, 0.5 * q + 0.5) * f, 0.5, 1.0);
}
