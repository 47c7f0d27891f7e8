//! Rust twins of `techniques/shaders/phong.vert` and `techniques/shaders/phong.frag`, line for line: the same
//! operations in the same order, so the reference rasteriser shades what lavapipe shades.
//! Where lavapipe's arithmetic differs from IEEE operations written plainly (fused
//! multiply-adds, its `pow`), the [`glsl`] helpers say what they reproduce.

use crate::phong::fx::Fx;
use crate::phong::uniforms::{DrawPush, FrameData, MaterialData};
use crate::srgb;
use reference::{Fragment, FragmentShader, Sampler, Texture2D};

/// Floats per vertex: position 3, normal 3, tangent 4, uv0 2, uv1 2, colour 4 (the
/// engine's `scene::Vertex`).
pub const VERTEX_FLOATS: usize = 18;
/// Varyings the vertex stage passes on: world 3, normal 3, tangent 4, uv 4, colour 4.
pub const VARYINGS: usize = 18;

/// GLSL built-ins as lavapipe evaluates them (measured bit-exact on lavapipe, see
/// `reference::gpu_math` and `tests/tests/shader_math.rs`): no fused multiply-adds,
/// `normalize` divides by the length, `pow` is gallivm's `exp2(log2(x) * y)`.
pub mod glsl {
    pub use reference::gpu_math::{
        clamp, dot3 as dot, inversesqrt, mat4_mul_vec4, max, mix, normalize3 as normalize, pow,
    };

    /// `mat3(m) * v`: the upper 3x3 of a column-major `mat4` times `v`.
    pub fn mat3_mul_vec3(m: &[[f32; 4]; 4], v: [f32; 3]) -> [f32; 3] {
        reference::gpu_math::mat3_mul_vec3(&reference::gpu_math::mat3_from_mat4(m), v)
    }

    /// `cross(a, b)`, each component `a.y * b.z - b.y * a.z` (and rotations), unfused.
    pub fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [
            a[1] * b[2] - b[1] * a[2],
            a[2] * b[0] - b[2] * a[0],
            a[0] * b[1] - b[0] * a[1],
        ]
    }
}

use glsl::*;

/// What the vertex stage gives the rasteriser: `gl_Position` and the varyings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexOut {
    /// Clip-space position.
    pub clip: [f32; 4],
    /// `v_world`, `v_normal`, `v_tangent`, `v_uv`, `v_color`, flattened.
    pub varyings: [f32; VARYINGS],
}

/// Twin of `phong.vert` `main`.
pub fn vertex(frame: &FrameData, draw: &DrawPush, v: &[f32; VERTEX_FLOATS]) -> VertexOut {
    let in_position = [v[0], v[1], v[2]];
    let in_normal = [v[3], v[4], v[5]];
    let in_tangent = [v[6], v[7], v[8], v[9]];
    let world = mat4_mul_vec4(
        &draw.model,
        [in_position[0], in_position[1], in_position[2], 1.0],
    );
    let clip = mat4_mul_vec4(&frame.view_proj, world);
    let n = mat3_mul_vec3(&draw.normal, in_normal);
    let t = mat3_mul_vec3(&draw.model, [in_tangent[0], in_tangent[1], in_tangent[2]]);
    let varyings = [
        world[0],
        world[1],
        world[2], // v_world
        n[0],
        n[1],
        n[2], // v_normal
        t[0],
        t[1],
        t[2],
        in_tangent[3], // v_tangent
        v[10],
        v[11],
        v[12],
        v[13], // v_uv
        v[14],
        v[15],
        v[16],
        v[17], // v_color
    ];
    VertexOut { clip, varyings }
}

/// A texture and its sampler, as bound to `base_color_map` or `normal_map`.
///
/// Sampling reproduces llvmpipe (`Texture2D::sample_implicit_lavapipe`, measured by
/// `tests/tests/texture_mip.rs`): per-quad LOD, 8-bit filtering for unorm, decode-then-
/// float filtering for sRGB, on `raw`'s RGBA8 levels (the blit-generated chain,
/// `Texture2D::generate_mipmaps_blit_lavapipe`, when `mipmapped`).
#[derive(Debug, Clone, Copy)]
pub struct BoundTexture<'a> {
    /// The levels as stored: each byte k as k / 255 (`Texture2D::from_rgba8`), with the
    /// mip chain lavapipe's blits make when `mipmapped`.
    pub raw: &'a Texture2D,
    /// The values the shader reads (sRGB decoded for colour textures), with the mip
    /// chain when the sampler uses one.
    pub decoded: &'a Texture2D,
    /// Whether the image format is `_SRGB`.
    pub srgb: bool,
    /// Sampler state.
    pub sampler: Sampler,
    /// Whether the sampler reads mip levels (`None` mipmap filter: level 0 only).
    pub mipmapped: bool,
}

impl BoundTexture<'_> {
    /// `texture(map, uv)` with implicit derivatives (the quad's coarse `ddx`, `ddy`), as
    /// lavapipe samples it: `Texture2D::sample_implicit_lavapipe` on `raw`, which holds
    /// the RGBA8 levels (with the blit-generated mip chain when `mipmapped`).
    #[inline(always)]
    pub fn sample(&self, uv: [f32; 2], ddx: [f32; 2], ddy: [f32; 2]) -> [f32; 4] {
        self.raw
            .sample_implicit_lavapipe(uv, ddx, ddy, &self.sampler, self.srgb, self.mipmapped)
    }
}

/// The material set (set 1) as the fragment stage sees it.
#[derive(Debug, Clone, Copy)]
pub struct MaterialBinding<'a> {
    /// `uniform Material`.
    pub data: MaterialData,
    /// `base_color_map`.
    pub base: BoundTexture<'a>,
    /// `normal_map`.
    pub normal: BoundTexture<'a>,
}

/// Twin of `phong_main.glsl` `main` (`phong.frag` with `fx` = [`Fx::NONE`], a
/// variant of it with its effects bound): the linear colour written to
/// `out_color`, or `None` for `discard`.
// Inlined into the rasteriser's tile loop, which the AVX2/FMA build compiles with
// hardware FMA for `mul_add` (same results, fewer library calls).
#[inline(always)]
pub fn fragment(
    frame: &FrameData,
    material: &MaterialBinding<'_>,
    fx: &Fx<'_>,
    f: &Fragment<VARYINGS>,
) -> Option<[f32; 4]> {
    let vr = &f.varyings;
    let v_world = [vr[0], vr[1], vr[2]];
    let v_normal = [vr[3], vr[4], vr[5]];
    let v_tangent = [vr[6], vr[7], vr[8], vr[9]];
    let m = &material.data;
    let pick = |set: u32, d: &[f32; VARYINGS]| {
        if set == 0 {
            [d[10], d[11]]
        } else {
            [d[12], d[13]]
        }
    };
    let base_uv = pick(m.flags[2], vr);
    let normal_uv = pick(m.flags[3], vr);

    let mut base = [
        m.diffuse[0] * vr[14],
        m.diffuse[1] * vr[15],
        m.diffuse[2] * vr[16],
        m.diffuse[3] * vr[17],
    ];
    if m.flags[0] != 0 {
        let t = material
            .base
            .sample(base_uv, pick(m.flags[2], &f.ddx), pick(m.flags[2], &f.ddy));
        for k in 0..4 {
            base[k] *= t[k];
        }
    }
    if m.params[3] > 0.0 && base[3] < m.params[3] {
        return None;
    }
    if m.options[0] != 0 {
        return Some(base);
    }

    let mut n = normalize(v_normal);
    if !f.front_facing {
        n = [-n[0], -n[1], -n[2]];
    }
    if m.flags[1] != 0 {
        let t = normalize([v_tangent[0], v_tangent[1], v_tangent[2]]);
        let c = cross(n, t);
        let b = [
            v_tangent[3] * c[0],
            v_tangent[3] * c[1],
            v_tangent[3] * c[2],
        ];
        let s = material.normal.sample(
            normal_uv,
            pick(m.flags[3], &f.ddx),
            pick(m.flags[3], &f.ddy),
        );
        let mut mm = [s[0] * 2.0 - 1.0, s[1] * 2.0 - 1.0, s[2] * 2.0 - 1.0];
        mm[0] *= m.params[2];
        mm[1] *= m.params[2];
        n = normalize([
            mm[0] * t[0] + mm[1] * b[0] + mm[2] * n[0],
            mm[0] * t[1] + mm[1] * b[1] + mm[2] * n[1],
            mm[0] * t[2] + mm[1] * b[2] + mm[2] * n[2],
        ]);
    }

    let cam = frame.camera_pos;
    let v = normalize([
        cam[0] - v_world[0],
        cam[1] - v_world[1],
        cam[2] - v_world[2],
    ]);
    let mut color = [
        frame.ambient[0] * base[0] + m.emissive[0],
        frame.ambient[1] * base[1] + m.emissive[1],
        frame.ambient[2] * base[2] + m.emissive[2],
    ];
    let light_mapped = match fx.light_map {
        Some(map) if m.options[1] != 0 => Some(map),
        _ => None,
    };
    if let Some(map) = light_mapped {
        let t = map.sample(
            [vr[12], vr[13]],
            [f.ddx[12], f.ddx[13]],
            [f.ddy[12], f.ddy[13]],
        );
        let scale = fx.data.lightmap[0];
        for k in 0..3 {
            color[k] += base[k] * (t[k] * scale);
        }
    }
    let lights = if light_mapped.is_some() {
        0
    } else {
        frame.counts[0] as usize
    };
    for (i, light) in frame.lights.iter().take(lights).enumerate() {
        let kind = light.position[3] as u32;
        let l;
        let mut attenuation = 1.0f32;
        if kind == 0 {
            l = [
                -light.direction[0],
                -light.direction[1],
                -light.direction[2],
            ];
        } else {
            let to_light = [
                light.position[0] - v_world[0],
                light.position[1] - v_world[1],
                light.position[2] - v_world[2],
            ];
            let d2 = dot(to_light, to_light);
            let k = inversesqrt(d2);
            l = [to_light[0] * k, to_light[1] * k, to_light[2] * k];
            attenuation = 1.0 / max(d2, 1e-4);
            if light.direction[3] > 0.0 {
                let r = d2 / (light.direction[3] * light.direction[3]);
                attenuation *= clamp(1.0 - r * r, 0.0, 1.0);
            }
            if kind == 2 {
                let cd = dot(
                    [light.direction[0], light.direction[1], light.direction[2]],
                    [-l[0], -l[1], -l[2]],
                );
                let s = clamp((cd - light.cone[0]) * light.cone[1], 0.0, 1.0);
                attenuation *= s * s;
            }
        }
        if fx.shadow_map.is_some() && i as i32 == fx.data.lights[0] {
            attenuation *= fx.shadow_2d(v_world);
        }
        if fx.shadow_cube.is_some() && i as i32 == fx.data.lights[1] {
            attenuation *= fx.shadow_cube([
                v_world[0] - light.position[0],
                v_world[1] - light.position[1],
                v_world[2] - light.position[2],
            ]);
        }
        let diffuse = max(dot(n, l), 0.0);
        let h = normalize([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
        let specular = if diffuse > 0.0 {
            pow(max(dot(n, h), 0.0), m.params[1])
        } else {
            0.0
        };
        for k in 0..3 {
            color[k] += light.color[k] * attenuation * (base[k] * diffuse + m.params[0] * specular);
        }
    }
    if let Some(env) = fx.env {
        let k = m.emissive[3];
        if k > 0.0 {
            let i = [-v[0], -v[1], -v[2]];
            // reflect(I, N) = I - 2 * dot(N, I) * N.
            let d2 = dot(n, i) * 2.0;
            let r = [i[0] - d2 * n[0], i[1] - d2 * n[1], i[2] - d2 * n[2]];
            let e = env.texture(r);
            for c in 0..3 {
                color[c] = mix(color[c], e[c], k);
            }
        }
    }
    Some([color[0], color[1], color[2], base[3]])
}

/// The fragment twin bound to a frame and a material, writing to an `_SRGB` target (the
/// store's sRGB encoding is applied to rgb, as the attachment does).
#[derive(Debug, Clone, Copy)]
pub struct PhongShader<'a> {
    /// Frame block.
    pub frame: &'a FrameData,
    /// Material set.
    pub material: MaterialBinding<'a>,
    /// Effects set ([`Fx::NONE`] for `phong.frag`).
    pub fx: Fx<'a>,
}

impl FragmentShader<VARYINGS> for PhongShader<'_> {
    const USES_DERIVATIVES: bool = true;
    // v_uv: the only varyings that are sampled with.
    const DERIVATIVE_VARYINGS: std::ops::Range<usize> = 10..14;
    #[inline(always)]
    fn shade(&self, f: &Fragment<VARYINGS>) -> Option<[f32; 4]> {
        let c = fragment(self.frame, &self.material, &self.fx, f)?;
        // The attachment's sRGB encoding as llvmpipe stores it; k / 255 converts back to
        // exactly k in the reference's unorm8 store.
        let e = srgb::store4([c[0], c[1], c[2], 0.0]).map(|k| k as f32 / 255.0);
        Some([e[0], e[1], e[2], c[3].clamp(0.0, 1.0)])
    }
}
