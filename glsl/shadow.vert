#version 450
// Depth-only shadow map: position transformed by light_clip * model.
layout(location = 0) in vec3 in_position;
layout(push_constant) uniform Push {
    mat4 light_clip_from_object;
} pc;

void main() {
    gl_Position = pc.light_clip_from_object * vec4(in_position, 1.0);
}
