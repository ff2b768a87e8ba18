// variant-of: surface.vert BOUNCE
// The surface pass's vertex shader: surface.vert plus each vertex's bounce irradiance
// (src/render/bounce.rs), passed to the fragment shader (see build.rs).
