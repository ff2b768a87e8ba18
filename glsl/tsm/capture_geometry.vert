// variant-of: capture.vert GEOMETRY
// The translucent shadow map's geometry-only capture (capture_geometry.frag).
