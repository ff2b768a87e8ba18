// Per-frame uniforms shared by the surface and translucency passes. Must match
// src/render/gpu_types.rs (std140).
#ifndef LUCENT_FRAME_GLSL
#define LUCENT_FRAME_GLSL

#define MAX_LIGHTS 4
#define LIGHT_DIRECTIONAL 0
#define LIGHT_POINT 1
#define LIGHT_SPOT 2

struct Light {
    vec4 position_type;       // xyz: position (mm, point/spot); w: LIGHT_* type
    vec4 direction_cos_outer; // xyz: direction the light travels; w: cos(outer cone)
    vec4 radiance_cos_inner;  // rgb: colour * intensity; w: cos(inner cone)
    mat4 shadow_matrix;       // world -> light clip space (shadow map: the whole scene)
    mat4 tsm_matrix;          // world -> light clip space of the translucent shadow map (fitted
                              // to the subsurface objects only, for finer texels)
    vec4 shadow_params;       // x: 1 if the light has a shadow map; y: 1/shadow map size; z: depth bias
};

layout(set = 0, binding = 0, std140) uniform FrameUniforms {
    mat4 view_proj;
    vec4 camera_position;     // xyz: mm; w: light count
    vec4 ambient;             // rgb: uniform ambient radiance; w: mm per camera-target pixel per mm
                              // of depth (2 tan(fov_y / 2) / height)
    Light lights[MAX_LIGHTS];
} frame;

// The light count. Compute passes that loop over the lights define LIGHT_COUNT_CONSTANT and take
// it as specialisation constant 0 (tsd/passes.rs, FastPipelines): lavapipe then unrolls their
// loops to the scene's lights, where it ran all MAX_LIGHTS iterations' code, masked off (a third
// of the TSD irradiance pass with two lights). It is read through a variable, so that no
// specialisation-constant expression reaches the SPIR-V (src/vk's reflection cannot evaluate
// those); the driver folds it all the same.
#ifdef LIGHT_COUNT_CONSTANT
layout(constant_id = 0) const int LIGHT_COUNT = MAX_LIGHTS;
#endif
int light_count() {
#ifdef LIGHT_COUNT_CONSTANT
    int count = LIGHT_COUNT;
    return count;
#else
    return int(frame.camera_position.w);
#endif
}

// Whether the sphere of radius r (mm) around p lies wholly outside the camera's view: beyond one
// of the frustum's side planes or behind its near plane (Vulkan clip depth 0..w). The planes are
// the rows of view_proj combined (Gribb and Hartmann), scaled to mm by their normals' length.
bool sphere_outside_view(vec3 p, float r) {
    mat4 m = frame.view_proj;
    vec4 r0 = vec4(m[0][0], m[1][0], m[2][0], m[3][0]);
    vec4 r1 = vec4(m[0][1], m[1][1], m[2][1], m[3][1]);
    vec4 r2 = vec4(m[0][2], m[1][2], m[2][2], m[3][2]);
    vec4 r3 = vec4(m[0][3], m[1][3], m[2][3], m[3][3]);
    vec4 planes[5] = vec4[5](r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2);
    for (int i = 0; i < 5; i++) {
        vec4 q = planes[i];
        if (dot(q.xyz, p) + q.w < -r * length(q.xyz)) {
            return true;
        }
    }
    return false;
}

#endif
