// Phong pass, fragment stage: per-pixel Blinn-Phong for up to 8 lights, tangent-space
// normal mapping, sRGB base colour; with the effects phong_fx.glsl adds when a variant
// defines them (FX_SHADOW_2D, FX_SHADOW_CUBE, FX_ENV, FX_LIGHTMAP). Included by phong.frag,
// which the build compiles once per variant's defines. Twin: shading/src/phong.rs `fragment`
// (line for line).
#include "phong.glsl"
#include "phong_fx.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec4 v_uv;
layout(location = 4) in vec4 v_color;

layout(location = 0) out vec4 out_color;

void main() {
    vec2 base_uv = material.flags.z == 0u ? v_uv.xy : v_uv.zw;
    vec2 normal_uv = material.flags.w == 0u ? v_uv.xy : v_uv.zw;

    vec4 base = material.diffuse * v_color;
    if (material.flags.x != 0u) {
        base *= texture(base_color_map, base_uv);
    }
    if (material.params.w > 0.0 && base.a < material.params.w) {
        discard;
    }

    if (material.options.x != 0u) {
        out_color = base;
        return;
    }

    // Interpolated normals are not unit length; back faces of double-sided materials
    // shade with the flipped normal.
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) {
        n = -n;
    }
    if (material.flags.y != 0u) {
        // TBN from the interpolated tangent and its handedness (MikkTSpace: the bitangent
        // is not interpolated but rebuilt, sign * cross(n, t)). Mirrored UVs have w = -1.
        vec3 t = normalize(v_tangent.xyz);
        vec3 b = v_tangent.w * cross(n, t);
        vec3 m = texture(normal_map, normal_uv).xyz * 2.0 - 1.0;
        m.xy *= material.params.z;
        n = normalize(m.x * t + m.y * b + m.z * n);
    }

    vec3 v = normalize(frame.camera_pos.xyz - v_world);
    vec3 color = frame.ambient.rgb * base.rgb + material.emissive.rgb;
#ifdef FX_LIGHTMAP
    // Static objects: the baked direct diffuse light (shadows included) replaces the
    // loop over lights.
    if (material.options.y != 0u) {
        color += base.rgb * (texture(light_map, v_uv.zw).rgb * fx.lightmap.x);
    } else
#endif
    for (uint i = 0u; i < frame.counts.x; i++) {
        Light light = frame.lights[i];
        uint kind = uint(light.position.w);
        vec3 l;
        float attenuation = 1.0;
        if (kind == LIGHT_DIRECTIONAL) {
            l = -light.direction.xyz;
        } else {
            vec3 to_light = light.position.xyz - v_world;
            float d2 = dot(to_light, to_light);
            l = to_light * inversesqrt(d2);
            attenuation = 1.0 / max(d2, 1e-4);
            if (light.direction.w > 0.0) {
                // glTF's recommended smooth range falloff.
                float r = d2 / (light.direction.w * light.direction.w);
                attenuation *= clamp(1.0 - r * r, 0.0, 1.0);
            }
            if (kind == LIGHT_SPOT) {
                float cd = dot(light.direction.xyz, -l);
                float s = clamp((cd - light.cone.x) * light.cone.y, 0.0, 1.0);
                attenuation *= s * s;
            }
        }
#ifdef FX_SHADOW_2D
        if (int(i) == fx.lights.x) {
            attenuation *= shadow_2d(v_world);
        }
#endif
#ifdef FX_SHADOW_CUBE
        if (int(i) == fx.lights.y) {
            attenuation *= shadow_cube(v_world - light.position.xyz);
        }
#endif
        float diffuse = max(dot(n, l), 0.0);
        vec3 h = normalize(l + v);
        float specular = diffuse > 0.0 ? pow(max(dot(n, h), 0.0), material.params.y) : 0.0;
        color += light.color.rgb * attenuation * (base.rgb * diffuse + material.params.x * specular);
    }
#ifdef FX_ENV
    // Mirror reflection of the environment, blended by the material's reflectivity.
    if (material.emissive.w > 0.0) {
        vec3 r = reflect(-v, n);
        color = mix(color, texture(env_map, r).rgb, material.emissive.w);
    }
#endif
    out_color = vec4(color, base.a);
}
