#version 450
// Sky box vertex stage: one triangle covering the whole viewport, from gl_VertexIndex
// alone, at depth 0 (inside the clip volume; the sky pipeline neither tests nor writes
// depth). Rust twin: `shading::skybox::vertex`.
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
