// Effects of the Phong pass (set 2), compiled in by the variants of phong.frag that
// define them (the build passes the defines). Each variant's set 2 holds only the bindings it uses (lavapipe 22.3.6
// crashes on bound sets with unwritten sampler bindings). Rust side: shading/src/fx.rs.
#ifndef PHONG_FX_GLSL
#define PHONG_FX_GLSL

#if defined(FX_SHADOW_2D) || defined(FX_SHADOW_CUBE) || defined(FX_ENV) || defined(FX_LIGHTMAP)
layout(set = 2, binding = 0, std140) uniform Effects {
    mat4 shadow_matrix;  // the 2D map's light clip from world (z in [0, 1])
    ivec4 lights;        // x: light with the 2D map, y: light with the cube map (-1: none), z: PCF radius r
    vec4 shadow;         // x: 1 / 2D map size; y, z: the cube faces' depth A + B / major axis
    vec4 lightmap;       // x: scale of the light map's texels
} fx;
#endif

#ifdef FX_SHADOW_2D
layout(set = 2, binding = 1) uniform sampler2DShadow shadow_map;

// Percentage-closer filtering: the mean of (2r+1)^2 depth comparisons one texel apart.
// Outside the light's frustum is lit.
float shadow_2d(vec3 world) {
    vec4 p = fx.shadow_matrix * vec4(world, 1.0);
    if (p.w <= 0.0) {
        return 1.0;
    }
    vec3 c = p.xyz / p.w;
    if (abs(c.x) > 1.0 || abs(c.y) > 1.0 || c.z > 1.0) {
        return 1.0;
    }
    vec2 uv = c.xy * 0.5 + 0.5;
    int r = fx.lights.z;
    float sum = 0.0;
    for (int y = -r; y <= r; y++) {
        for (int x = -r; x <= r; x++) {
            sum += texture(shadow_map, vec3(uv + vec2(float(x), float(y)) * fx.shadow.x, c.z));
        }
    }
    float taps = float(2 * r + 1);
    return sum / (taps * taps);
}
#endif

#ifdef FX_SHADOW_CUBE
layout(set = 2, binding = 2) uniform samplerCubeShadow shadow_cube_map;

// The cube map holds each face's perspective depth; a point's own depth in the face that
// sees it follows from its largest coordinate (the face's view axis): A + B / major.
float shadow_cube(vec3 d) {
    vec3 a = abs(d);
    float major = max(a.x, max(a.y, a.z));
    // Past the far plane is lit, as the cleared depth (1.0) says.
    float z = min(fx.shadow.y + fx.shadow.z / major, 1.0);
    return texture(shadow_cube_map, vec4(d, z));
}
#endif

#ifdef FX_ENV
layout(set = 2, binding = 3) uniform samplerCube env_map;
#endif

#ifdef FX_LIGHTMAP
layout(set = 2, binding = 4) uniform sampler2D light_map;
#endif

#endif
