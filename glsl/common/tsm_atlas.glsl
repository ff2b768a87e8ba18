// Placement of TSM hierarchy levels 1.. in one atlas of (3/4 size0) x (1/2 size0) texels:
// level 1 at the origin, level l >= 2 in the column to its right, stacked downwards.
#ifndef LUCENT_TSM_ATLAS_GLSL
#define LUCENT_TSM_ATLAS_GLSL
ivec2 tsm_atlas_offset(int level, int size0) {
    if (level <= 1) {
        return ivec2(0);
    }
    return ivec2(size0 / 2, size0 / 2 - (size0 >> (level - 1)));
}
#endif
