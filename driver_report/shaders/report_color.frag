#version 450
// Driver report: writes the provoking vertex's colour (report_color.vert). Under
// RECTANGULAR_SMOOTH lines the driver multiplies alpha by the coverage.
layout(location = 0) flat in vec4 v_color;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = v_color;
}
