#version 450
// Driver report, derivatives probe: f(x, y) = x*x + 3*x*y at the pixel centre (exact in
// f32 for these sizes); writes (dFdxCoarse, dFdyCoarse, dFdxFine, dFdyFine) of f.
layout(location = 0) out vec4 o0;

void main() {
    float x = gl_FragCoord.x;
    float y = gl_FragCoord.y;
    float f = x * x + 3.0 * x * y;
    o0 = vec4(dFdxCoarse(f), dFdyCoarse(f), dFdxFine(f), dFdyFine(f));
}
