#version 450
// Visibility pre-pass: per pixel, the map coordinate, object and map footprint (derivatives) of
// the surface the camera sees; WORLD (cull_gbuffer_world.frag, tsd+tsm) also its world position,
// for the translucency term's back points.
layout(push_constant) uniform Push {
    mat4 model;
    vec4 albedo;
    vec4 params;
    uvec4 flags;
    uvec4 extra;  // y: object index
} pc;

#ifdef WORLD
layout(location = 0) in vec3 in_world;
#endif
layout(location = 1) in vec2 in_t;
layout(location = 0) out vec4 out_map;    // map coordinate t, object index + 1, 1
#ifdef WORLD
layout(location = 1) out vec4 out_world;  // world position (mm), 1
layout(location = 2) out vec4 out_footprint;  // dt/dx, dt/dy: the map area one pixel spans
#else
layout(location = 1) out vec4 out_footprint;
#endif

void main() {
    out_map = vec4(in_t, float(pc.extra.y) + 1.0, 1.0);
#ifdef WORLD
    out_world = vec4(in_world, 1.0);
#endif
    // At grazing angles a pixel of this pass spans many texels, which the camera passes'
    // pixels between this pass's see.
    out_footprint = vec4(dFdx(in_t), dFdy(in_t));
}
