#version 450
// Driver report (driver_report/src/probes/pictures.rs): clip-space xy and a flat RGBA
// colour per vertex; the points probe reads the point size from position.z.
layout(location = 0) in vec4 in_position;
layout(location = 1) in vec4 in_color;
layout(location = 0) flat out vec4 v_color;

void main() {
    gl_Position = vec4(in_position.xy, 0.0, 1.0);
    gl_PointSize = in_position.z;
    v_color = in_color;
}
