// variant-of: cull_gbuffer.frag WORLD
// The visibility pre-pass with the world position too, for tsd+tsm's back-point culling.
