// Translucent shadow map helpers. Needs frame.glsl.
#ifndef LUCENT_TSM_GLSL
#define LUCENT_TSM_GLSL

// Distance to light `i` in mm: from the light's position for spot lights; along the light's
// direction (from the world origin's plane) for directional lights. Only differences matter.
float light_distance(int i, vec3 p) {
    Light li = frame.lights[i];
    if (int(li.position_type.w) == LIGHT_DIRECTIONAL) {
        return dot(p, normalize(li.direction_cos_outer.xyz));
    }
    return length(p - li.position_type.xyz);
}

// Light-clip projection of p into light i's maps: xy in [0, 1] (inside when true).
bool tsm_project(int i, vec3 p, out vec2 uv) {
    vec4 c = frame.lights[i].tsm_matrix * vec4(p, 1.0);
    vec3 ndc = c.xyz / c.w;
    uv = ndc.xy * 0.5 + 0.5;
    return all(greaterThanEqual(uv, vec2(0.0))) && all(lessThanEqual(uv, vec2(1.0))) && ndc.z >= 0.0 && ndc.z <= 1.0;
}

// The geometry-only light-view map (texture-space diffusion's translucency, capture.frag
// GEOMETRY) packs a texel in a uvec4: x the map coordinate (u, 1 - v) as two 16-bit unorms
// (1/65536 of the atlas), y the object index + 1 (0: no surface, the clear value), z the distance
// to the light (float bits), w the light-facing geometric normal, octahedral, as two 16-bit
// snorms.
vec2 tsm_octahedral(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 o = n.xy;
    if (n.z < 0.0) {
        o = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return o;
}

uvec4 tsm_geometry_pack(vec2 uv, uint object_plus_one, float dist, vec3 n) {
    return uvec4(packUnorm2x16(uv), object_plus_one, floatBitsToUint(dist), packSnorm2x16(tsm_octahedral(n)));
}

vec2 tsm_geometry_uv(uvec4 g) {
    return unpackUnorm2x16(g.x);
}

// The object index + 1 (0: no surface).
uint tsm_geometry_object(uvec4 g) {
    return g.y;
}

float tsm_geometry_distance(uvec4 g) {
    return uintBitsToFloat(g.z);
}

vec3 tsm_geometry_normal(uvec4 g) {
    vec2 o = unpackSnorm2x16(g.w);
    vec3 n = vec3(o, 1.0 - abs(o.x) - abs(o.y));
    float t = max(-n.z, 0.0);
    n.xy += vec2(n.x >= 0.0 ? -t : t, n.y >= 0.0 ? -t : t);
    return normalize(n);
}

// Where the centre tap's thickness m_c bounds the light through a part below 0.1 % of the light
// that entered its back, the translucency term (tsm_back.glsl) skips its filter and the culling
// (tsd/cull_scatter.comp) marks no back point: the filter's taps lie within 2 mm of the centre's
// depth, so the filtered thickness m >= m_c - 2; d >= m |n_back . l|; and the weight is at most
// S(|n_back . l|), S the graze smoothstep (tsm_back.glsl). So the term is at most
// max_g S(g) exp(-((m_c - 2) g)^2 / 2 sigma_max^2) times sum_i t_i blur_i, which is under 1e-3
// from (m_c - 2) / sigma_max = 34.5 on (tests/tsm.rs checks the constant).
const float TSM_OPAQUE_SIGMAS = 35.0;

#endif
