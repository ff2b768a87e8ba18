#version 450
// One axis of one level of the optimised blur chain (src/render/tsd/plan.rs), over the tiles of
// a culled list: the input's colour (the irradiance map or the previous level; no pass reads
// a level's alpha, which is 1, and its sums were an eighth of the chain) blurred along `direction`
// and decimated along it to the output's resolution (1x, 2x, 4x ...; the other axis keeps the
// input's). The Gaussian is sampled at the input's texel centres, at the output texel's exact
// position, so the kernel is also the anti-aliasing filter of the decimation. Each tap is one
// unfiltered fetch (on lavapipe a bilinear fetch costs more than the two it would merge).
//
// Variance: the output's samples must have v_out minus what their resolution adds when the final
// pass upsamples them (plan::upsampling_variance), the input's have v_in minus its own; the
// blur is the difference, per axis and texel with the stretch (mm per texel) of this texel.
#extension GL_EXT_control_flow_attributes : require
// Each invocation computes N neighbouring outputs along the blur axis and fetches each input
// tap once for all of them: a tile of 8x8 outputs takes 64 / N invocations. On lavapipe most of
// a pass went to per-invocation work (tile, stretch, the variance) and to taps fetched again by
// the neighbour. N = 8, a tile's row, in two halves of one kernel each: 5 % less than 4.
const int N = 8;
// Input texels between neighbouring outputs: 2^(output shift - input shift), one pipeline each
// (chain_s2/s4/s8.comp). A half's kernels are one kernel moved by STRIDE taps, so a window
// of the last (N - 1) STRIDE + 1 taps slides over the input and each step adds the kernel's
// weight times the window's taps 0, STRIDE, 2 STRIDE...: one weight, no per-output range test
// (on lavapipe every branch runs masked: the tests were about a third of the pass).
#if defined(STRIDE8)
const int STRIDE = 8;
#elif defined(STRIDE4)
const int STRIDE = 4;
#elif defined(STRIDE2)
const int STRIDE = 2;
#else
const int STRIDE = 1;
#endif
const int WIN = (N - 1) * STRIDE + 1;
layout(local_size_x = 64 / N) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1) uniform sampler2D stretch;  // mm per texel at the largest resolution
layout(set = 0, binding = 2, rgba16f) uniform writeonly image2D dst;
layout(set = 0, binding = 3, std430) readonly buffer Tiles {
    uint tiles[];  // (tile y << 16) | tile x, from cull_lists.comp
};
layout(push_constant) uniform Push {
    vec2 direction;     // (1, 0): U, (0, 1): V
    float v_out;        // mm^2
    float v_in;         // mm^2 (0: the irradiance map)
    float out_scale;    // output texel / largest-resolution texel, along the direction
    float in_scale;     // input texel / largest-resolution texel, along the direction
    float class_scale;  // the class's texel / largest-resolution texel
    uint tile_offset;
    float uniform_mm_per_texel;  // > 0: instead of the stretch map (no stretch correction)
} pc;

// plan::upsampling_variance
float upsampling_variance(float coarse, float fine) {
    return coarse <= fine * 1.01 ? 0.0 : (coarse * coarse - fine * fine) / 6.0 + fine * fine / 4.0;
}

const int MAX_RADIUS = 16;

void main() {
    uint tile = tiles[pc.tile_offset + gl_WorkGroupID.x];
    bool along_x = pc.direction.x > 0.5;
    int i = int(gl_LocalInvocationIndex);
    // Along x, rows of 8 / N invocations; along y, columns.
    ivec2 p0 = ivec2(tile & 0xffffu, tile >> 16) * 8 + (along_x ? ivec2(N * (i % (8 / N)), i / (8 / N)) : ivec2(i % 8, N * (i / 8)));
    ivec2 step = along_x ? ivec2(1, 0) : ivec2(0, 1);
    ivec2 size = imageSize(dst);
    ivec2 in_size = textureSize(src, 0);
    int n_out = along_x ? size.x : size.y;
    int n_in = along_x ? in_size.x : in_size.y;
    // Taps at the input's texel centres, fetched without filtering (clamped to the edge, as the
    // sampler's addressing did); the other axis is not decimated, so its index is this texel's.
    int o = along_x ? p0.y : p0.x;
    if (o >= (along_x ? size.y : size.x)) {
        return;
    }
    #define TAP(j) texelFetch(src, along_x ? ivec2(clamp(j, 0, n_in - 1), o) : ivec2(o, clamp(j, 0, n_in - 1)), 0)

    // Each half of the N outputs shares one kernel: the stretch is read once, at the half's
    // centre (it changes over many texels; per output, its bilinear fetches were a sixth of the
    // pass on lavapipe; one read for all eight moved the renders by up to 0.3 % against the
    // reference path), and the output texel centres are STRIDE input texels apart, so every
    // output's kernel is its half's first moved by n * STRIDE taps.
    int q0 = along_x ? p0.x : p0.y;
    const int H = N / 2;
    // Per half: its first output's taps, relative to output 0 (rel .. rel + len - 1), and its
    // weights. A narrow blur (below 0.6 input texels, nothing decimated) takes three taps
    // [a, 1 - 2a, a] with a = sigma^2 / 2, the exact variance; a wider one the Gaussian
    // exp(k (j - xc)^2) by recurrence: each weight is the previous times r, and r grows by
    // g = exp(2k) per tap (GPU Gems 3, ch. 40).
    int rel[2];
    int len[2];
    float a[2];
    float w[2];
    float r[2];
    float g[2];
    [[unroll]] for (int hf = 0; hf < 2; hf++) {
        vec2 tc = (vec2(p0) + 0.5 + (float(hf * H) + 0.5 * float(H - 1)) * vec2(step)) / vec2(size);
        float s = pc.uniform_mm_per_texel > 0.0 ? pc.uniform_mm_per_texel : dot(texture(stretch, tc).xy, pc.direction);
        float h_in = s * pc.in_scale;
        float h_out = s * pc.out_scale;
        float h = s * pc.class_scale;
        float dv = (pc.v_out - upsampling_variance(h_out, h)) - max(pc.v_in - upsampling_variance(h_in, h), 0.0);
        float sigma = h_in > 1e-8 ? sqrt(max(dv, 0.0)) / h_in : 0.0;
        // The half's first output's centre in input texel indices (centre of texel j at j).
        float xc = (float(q0 + hf * H) + 0.5) * float(n_in) / float(n_out) - 0.5;
        int lo;
        a[hf] = -1.0;
        w[hf] = 0.0;
        r[hf] = 0.0;
        g[hf] = 0.0;
        if (n_in == n_out && sigma < 0.6) {
            a[hf] = 0.5 * sigma * sigma;
            lo = int(xc + 0.5) - 1;
            len[hf] = 3;
        } else {
            float sg = max(sigma, 0.3);
            float radius = min(ceil(3.0 * sg), float(MAX_RADIUS));
            lo = int(floor(xc - radius));
            len[hf] = int(ceil(xc + radius)) - lo + 1;
            float k = -0.5 / (sg * sg);
            float d0 = float(lo) - xc;
            w[hf] = exp(k * d0 * d0);
            r[hf] = exp(k * (2.0 * d0 + 1.0));
            g[hf] = exp(2.0 * k);
        }
        rel[hf] = lo - hf * H * STRIDE;
    }
    // The window's first tap, and where each half's kernel starts and ends in its steps.
    int lo0 = min(rel[0], rel[1]);
    int first[2] = int[2](rel[0] - lo0, rel[1] - lo0);
    int steps = max(first[0] + len[0], first[1] + len[1]);
    vec3 sum[N];
    [[unroll]] for (int n = 0; n < N; n++) {
        sum[n] = vec3(0.0);
    }
    float wsum[2] = float[2](0.0, 0.0);
    // win[m] holds tap lo0 + d + m at step d.
    vec3 win[WIN];
    [[unroll]] for (int m = 1; m < WIN; m++) {
        win[m] = TAP(lo0 + m - 1).rgb;
    }
    for (int d = 0; d < steps; d++) {
        [[unroll]] for (int m = 0; m < WIN - 1; m++) {
            win[m] = win[m + 1];
        }
        win[WIN - 1] = TAP(lo0 + d + WIN - 1).rgb;
        float wn[2];
        [[unroll]] for (int hf = 0; hf < 2; hf++) {
            int e = d - first[hf];
            bool on = e >= 0 && e < len[hf];
            wn[hf] = on ? (a[hf] >= 0.0 ? (e == 1 ? 1.0 - 2.0 * a[hf] : a[hf]) : w[hf]) : 0.0;
            wsum[hf] += wn[hf];
            w[hf] = on ? w[hf] * r[hf] : w[hf];
            r[hf] = on ? r[hf] * g[hf] : r[hf];
        }
        [[unroll]] for (int n = 0; n < N; n++) {
            sum[n] += wn[n / H] * win[n * STRIDE];
        }
    }
    [[unroll]] for (int n = 0; n < N; n++) {
        ivec2 p = p0 + n * step;
        if (p.x < size.x && p.y < size.y) {
            imageStore(dst, p, vec4(sum[n] / max(wsum[n / H], 1e-20), 1.0));
        }
    }
}
