// variant-of: cull_gbuffer.vert WORLD
// The visibility pre-pass passing on the world position too (cull_gbuffer_world.frag).
