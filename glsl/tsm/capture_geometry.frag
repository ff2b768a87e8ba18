// variant-of: capture.frag GEOMETRY
// The translucent shadow map's geometry only, for texture-space diffusion's translucency term.
