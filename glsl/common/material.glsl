// Material inputs shared by the surface passes: push constants, textures, normal mapping.
// Needs the albedo/normal/roughness/specular samplers declared before inclusion, unless
// MATERIAL_PUSH_ONLY.
#ifndef LUCENT_MATERIAL_GLSL
#define LUCENT_MATERIAL_GLSL

layout(push_constant) uniform Push {
    mat4 model;
    vec4 albedo;   // rgb: albedo factor; a: boundary diffuse reflectance from outside (sss.glsl)
    vec4 params;   // x: roughness, y: eta, z: specular scale, w: pre-scatter albedo mix (TSD)
    vec4 oblique;  // rgb: slope k of the gain 1 + k (1 - cos_t); a: exit moment m2 (sss.glsl)
    uvec4 extra;   // x: light index (TSM pass), y: object index, z: texture bits (TEX_*)
} pc;

const uint TEX_ALBEDO = 1u;
const uint TEX_NORMAL = 2u;
const uint TEX_ROUGHNESS = 4u;
const uint TEX_SPECULAR = 8u;

#ifndef MATERIAL_PUSH_ONLY
// (MATERIAL_PUSH_ONLY: the push constants alone, for a shader without the material textures.)
#define MATERIAL_TEXTURE(s, uv) texture(s, uv)

struct SurfacePoint {
    vec3 n;
    vec3 albedo;
    float roughness;
    float spec_scale;
};

SurfacePoint surface_point(vec3 world, vec3 normal, vec2 uv_obj, vec4 tangent, bool front_facing) {
    // OBJ convention: v = 0 at the bottom row, so flip for Vulkan's top-left texture origin.
    vec2 uv = vec2(uv_obj.x, 1.0 - uv_obj.y);
    SurfacePoint s;
    vec3 n = normalize(normal);
    if (!front_facing) {
        n = -n;
    }
    if ((pc.extra.z & TEX_NORMAL) != 0u) {
        vec3 t = tangent.xyz - n * dot(n, tangent.xyz);
        if (dot(t, t) > 1e-12) {
            t = normalize(t);
            vec3 b = cross(n, t) * (tangent.w < 0.0 ? -1.0 : 1.0);
            vec3 tn = MATERIAL_TEXTURE(normal_tex, uv).xyz * 2.0 - 1.0;
            n = normalize(t * tn.x + b * tn.y + n * tn.z);
        }
    }
    s.n = n;
    s.albedo = pc.albedo.rgb;
    if ((pc.extra.z & TEX_ALBEDO) != 0u) {
        s.albedo *= MATERIAL_TEXTURE(albedo_tex, uv).rgb;
    }
    s.roughness = pc.params.x;
    if ((pc.extra.z & TEX_ROUGHNESS) != 0u) {
        s.roughness *= MATERIAL_TEXTURE(roughness_tex, uv).g;
    }
    s.roughness = clamp(s.roughness, 0.02, 1.0);
    s.spec_scale = pc.params.z;
    if ((pc.extra.z & TEX_SPECULAR) != 0u) {
        s.spec_scale *= MATERIAL_TEXTURE(specular_tex, uv).r;
    }
    return s;
}
#endif

#endif
