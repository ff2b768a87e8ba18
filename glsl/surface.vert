#version 450
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;

layout(push_constant) uniform Push {
    mat4 model;
    vec4 albedo;       // rgb: diffuse albedo multiplier
    vec4 params;       // x: roughness, y: eta, z: specular scale
    uvec4 flags;       // x: albedo tex, y: normal tex, z: roughness tex, w: specular tex
    uvec4 extra;       // x: light index (TSM pass), y: object index
} pc;

layout(location = 0) out vec3 out_world;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec4 out_tangent;
#ifdef BOUNCE
// This draw's range of the frame's bounce buffer: each vertex's irradiance from light bounced
// off other surfaces (src/render/bounce.rs; zeros without interreflection).
layout(set = 0, binding = 20, std430) readonly buffer Bounce {
    vec4 bounce[];
};
layout(location = 4) out vec3 out_bounce;
#endif
// The surface pass's depth pre-pass runs this shader too, and the shading draws must get the
// same depths to the bit: no contraction into fused multiply-adds that one compilation might
// choose and the other not. (`invariant gl_Position` would say it directly, but Debian 12's
// validation layers warn about its decoration on a gl_PerVertex member, and tests fail on
// warnings.)

void main() {
    precise vec4 world = pc.model * vec4(in_position, 1.0);
    mat3 nmat = transpose(inverse(mat3(pc.model)));
    out_world = world.xyz;
    out_normal = nmat * in_normal;
    out_uv = in_uv;
    out_tangent = vec4(mat3(pc.model) * in_tangent.xyz, in_tangent.w);
#ifdef BOUNCE
    out_bounce = bounce[gl_VertexIndex].rgb;
#endif
    precise vec4 clip = frame.view_proj * world;
    gl_Position = clip;
}
