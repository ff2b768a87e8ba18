// variant-of: ../surface.frag TSD_TEXTURE TSM_BACK
// Optimised texture-space diffusion plus light through thin parts, gathered per pixel from the
// translucent shadow maps and the optimised chain's levels (see build.rs).
