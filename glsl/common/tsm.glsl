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

#endif
