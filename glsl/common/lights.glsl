// Light evaluation with shadow maps. Needs frame.glsl and a `shadow_maps` sampler array.
#ifndef LUCENT_LIGHTS_GLSL
#define LUCENT_LIGHTS_GLSL

// Direction towards the light and the irradiance at normal incidence (before N.L) at `p`.
void light_at(int i, vec3 p, out vec3 to_light, out vec3 irradiance) {
    Light li = frame.lights[i];
    int type = int(li.position_type.w);
    if (type == LIGHT_DIRECTIONAL) {
        to_light = -normalize(li.direction_cos_outer.xyz);
        irradiance = li.radiance_cos_inner.rgb;
        return;
    }
    vec3 d = li.position_type.xyz - p;
    float dist2 = max(dot(d, d), 1e-6);
    to_light = d * inversesqrt(dist2);
    irradiance = li.radiance_cos_inner.rgb / dist2;
    if (type == LIGHT_SPOT) {
        float c = dot(-to_light, normalize(li.direction_cos_outer.xyz));
        irradiance *= smoothstep(li.direction_cos_outer.w, li.radiance_cos_inner.w, c);
    }
}

// Fraction of light `i` reaching `p` (1 = lit), 3x3 PCF on a comparison sampler: the 3x3
// bilinear taps as four comparison gathers of the 4x4 texels they cover, weighted per column
// and row by (1 - f, 1, 1, f) (f: the point's fraction between texel centres). The same values
// as nine filtered taps (bit for bit on lavapipe, at three quarters of the baseline's surface
// pass; compute shaders have no derivatives for the filtered ones). Compute shaders index the
// lights by constants (an unrolled loop: LLVM 15 in lavapipe fails to compile a dynamically
// indexed comparison sampler there); fragment shaders need not.
float shadow_at(int i, vec3 p, vec3 n) {
    Light li = frame.lights[i];
    if (li.shadow_params.x < 0.5) {
        return 1.0;
    }
    float texel = li.shadow_params.y;
    vec4 c = li.shadow_matrix * vec4(p, 1.0);
    vec3 ndc = c.xyz / c.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || ndc.z > 1.0) {
        return 1.0;
    }
    float z = ndc.z - li.shadow_params.z;
    vec2 st = uv / texel - 0.5;
    vec2 b = floor(st);
    vec2 f = st - b;
    vec4 wx = vec4(1.0 - f.x, 1.0, 1.0, f.x);
    vec4 wy = vec4(1.0 - f.y, 1.0, 1.0, f.y);
    float sum = 0.0;
    for (int by = 0; by < 2; by++) {
        for (int bx = 0; bx < 2; bx++) {
            // Covers columns 2 bx, 2 bx + 1 and rows 2 by, 2 by + 1 of the 4x4 block; the
            // components are (x0, y1), (x1, y1), (x1, y0), (x0, y0).
            vec4 g = textureGather(shadow_maps[i], (b + vec2(2 * bx, 2 * by)) * texel, z);
            float x0 = wx[2 * bx];
            float x1 = wx[2 * bx + 1];
            float y0 = wy[2 * by];
            float y1 = wy[2 * by + 1];
            sum += g.x * x0 * y1 + g.y * x1 * y1 + g.z * x1 * y0 + g.w * x0 * y0;
        }
    }
    return sum / 9.0;
}

#endif
