// Shared by the shader-math probes (probe_math.vert, probe_math.frag): item `i` of the
// storage buffer goes through the operation `pc.op` and the two results are returned.
// Used by tests/tests/shader_math.rs to measure how lavapipe evaluates GLSL maths.
#ifndef PROBE_OPS_GLSL
#define PROBE_OPS_GLSL

struct Item {
    mat4 m;
    vec4 a;
    vec4 b;
    vec4 c;
};

layout(std430, set = 0, binding = 0) readonly buffer Items { Item items[]; };

layout(push_constant) uniform Push {
    uint op;
    uint width;
    uint height;
    uint pad;
} pc;

void probe_ops(uint i, out vec4 o0, out vec4 o1) {
    Item it = items[i];
    vec4 a = it.a;
    vec4 b = it.b;
    vec4 c = it.c;
    o0 = vec4(0.0);
    o1 = vec4(0.0);
    switch (pc.op) {
    case 0u:
        o0 = it.m * a;
        o1 = vec4(mat3(it.m) * a.xyz, 0.0);
        break;
    case 1u:
        o0 = fma(a, b, c);
        o1 = a * b + c;
        break;
    case 2u:
        o0 = vec4(normalize(a.xyz), dot(a.xyz, b.xyz));
        o1 = vec4(length(a.xyz), inversesqrt(a.w), sqrt(b.w), 1.0 / c.w);
        break;
    case 3u:
        o0 = pow(a, b);
        o1 = vec4(exp2(c.x), log2(c.y), exp(c.z), log(c.w));
        break;
    case 4u:
        o0 = vec4(smoothstep(a.x, a.y, a.z), clamp(b.x, b.y, b.z), mix(c.x, c.y, c.z),
                  max(a.w, b.w));
        o1 = vec4(min(a.w, b.w), clamp(c.w, 0.0, 1.0), a.x / b.x, a.y * b.y - c.y);
        break;
    case 5u:
        o0 = a;
        o1 = a;
        break;
    case 6u:
        o0 = vec4(it.m[0].xyz * a.x + it.m[1].xyz * a.y, 0.0);
        o1 = vec4(it.m[0].x * a.x + it.m[0].y * a.y + it.m[0].z * a.z, 0.0, 0.0, 0.0);
        break;
    }
}

#endif
