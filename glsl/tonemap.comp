#version 450
// Linear HDR -> tone-mapped, sRGB-encoded RGBA8 (ACES fit by Narkowicz 2015).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D hdr;
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D ldr;
layout(push_constant) uniform Push {
    float exposure;
} pc;

vec3 aces(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

vec3 srgb_encode(vec3 c) {
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(ldr);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    vec3 c = texelFetch(hdr, p, 0).rgb * pc.exposure;
    imageStore(ldr, p, vec4(srgb_encode(aces(c)), 1.0));
}
