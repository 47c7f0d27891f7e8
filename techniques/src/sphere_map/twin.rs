//! The Rust twins of `techniques/shaders/envmap.vert` and `techniques/shaders/envmap.frag`, line for line:
//! mirror spheres that reflect the view ray about the normal and look the reflected
//! direction up either in a cube map (by the world direction) or in a sphere map (by the
//! direction in the current camera's eye space, OpenGL's `GL_SPHERE_MAP` formula with t
//! flipped for Vulkan's t = 0 at the image's first row).
//!
//! The arithmetic is lavapipe's (`reference::gpu_math`: unfused, `mat * vec` accumulated
//! from the last column, `normalize` dividing by the length, `reflect` lowered by
//! `vtn_glsl450.c` to `I - 2 * (dot(I, N) * N)` with separate rounded operations); the
//! cube lookup is lavapipe's face selection and NEAREST texel
//! (`reference::texture::cube_texel_nearest_lavapipe`, via [`SkyCube::texture`]), and the
//! sphere map is sampled as lavapipe samples an `R8G8B8A8_SRGB` image with one level
//! (`reference::Texture2D::sample_implicit_lavapipe`: texels decoded to linear, then
//! filtered in float).

use crate::phong::uniforms::FrameData;
use crate::sky::twin::SkyCube;
use crate::srgb;
use reference::gpu_math::normalize3 as normalize;
use reference::gpu_math::{dot3, length3, mat3_from_mat4, mat3_mul_vec3, mat4_mul_vec4, max};
use reference::raster::{Fragment, FragmentShader};
use reference::{Sampler, Texture2D};

/// `ENV_CUBE` of `techniques/shaders/envmap.glsl`: reflect through the cube map.
pub const ENV_CUBE: u32 = 0;
/// `ENV_SPHERE` of `techniques/shaders/envmap.glsl`: reflect through the sphere map.
pub const ENV_SPHERE: u32 = 1;

/// Varyings the vertex stage passes on: `v_world` 3, `v_normal` 3.
pub const VARYINGS: usize = 6;

/// `EnvPush` of `techniques/shaders/envmap.glsl` (std430 push constants, 96 bytes, both stages).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EnvPush {
    /// View from world of the current camera, column-major (the fragment stage uses the
    /// upper 3x3 to take the reflected direction into eye space).
    pub view: [[f32; 4]; 4],
    /// xyz: the sphere's centre in world space; w: its radius.
    pub sphere: [f32; 4],
    /// x: [`ENV_CUBE`] or [`ENV_SPHERE`]; yzw unused.
    pub mode: [u32; 4],
}

/// A sphere map as the mirror pipeline binds it: `R8G8B8A8_SRGB`, one level, sampled
/// with `sampler` (the engine's sampler has no mipmap filter: LOD clamped to 0).
#[derive(Debug, Clone)]
pub struct SphereMap {
    /// The texels as stored (each byte k as k / 255, [`Texture2D::from_rgba8`]).
    pub raw: Texture2D,
    /// Filters and address modes.
    pub sampler: Sampler,
}

impl SphereMap {
    /// `texture(sphere_map, uv)` on lavapipe: one level, so the quad's derivatives do not
    /// matter (the level is 0 and the mag filter applies, as with min == mag).
    #[inline(always)]
    pub fn texture(&self, uv: [f32; 2]) -> [f32; 4] {
        self.raw
            .sample_implicit_lavapipe(uv, [0.0; 2], [0.0; 2], &self.sampler, true, false)
    }
}

/// What the vertex stage gives the rasteriser: `gl_Position` and the varyings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexOut {
    /// Clip-space position.
    pub clip: [f32; 4],
    /// `v_world`, `v_normal`.
    pub varyings: [f32; VARYINGS],
}

/// `envmap.vert`: the unit sphere's vertex at `position` with `normal`, moved to the
/// push constants' sphere.
pub fn vertex(
    frame: &FrameData,
    push: &EnvPush,
    position: [f32; 3],
    normal: [f32; 3],
) -> VertexOut {
    let s = push.sphere;
    // vec3 world = pc.sphere.xyz + pc.sphere.w * in_position;
    let world = [
        s[0] + s[3] * position[0],
        s[1] + s[3] * position[1],
        s[2] + s[3] * position[2],
    ];
    // gl_Position = frame.view_proj * vec4(world, 1.0);
    let clip = mat4_mul_vec4(&frame.view_proj, [world[0], world[1], world[2], 1.0]);
    VertexOut {
        clip,
        varyings: [
            world[0], world[1], world[2], normal[0], normal[1], normal[2],
        ],
    }
}

/// GLSL `reflect(i, n)` as lavapipe evaluates it (`vtn_glsl450.c`):
/// `i - 2 * (dot(i, n) * n)`, every operation rounded on its own.
#[inline(always)]
pub fn reflect(i: [f32; 3], n: [f32; 3]) -> [f32; 3] {
    let d = dot3(i, n);
    [0, 1, 2].map(|k| i[k] - 2.0 * (d * n[k]))
}

/// The sphere-map coordinates of eye-space direction `e` (the fragment stage's formula):
/// `m = 2 |e + (0, 0, 1)|`, `uv = (e.x, -e.y) / max(m, 1e-6) + 0.5`.
#[inline(always)]
pub fn sphere_map_uv(e: [f32; 3]) -> [f32; 2] {
    // float m = 2.0 * length(vec3(e.xy, e.z + 1.0));
    let m = 2.0 * length3([e[0], e[1], e[2] + 1.0]);
    // vec2 uv = vec2(e.x, -e.y) / max(m, 1e-6) + 0.5;
    let d = max(m, 1e-6);
    [e[0] / d + 0.5, -e[1] / d + 0.5]
}

/// `envmap.frag`: the linear colour of the fragment with varyings `v` (`v_world`,
/// `v_normal`).
#[inline(always)]
pub fn fragment(
    frame: &FrameData,
    push: &EnvPush,
    cube: &SkyCube,
    sphere: &SphereMap,
    v: &[f32; VARYINGS],
) -> [f32; 4] {
    // vec3 n = normalize(v_normal);
    let n = normalize([v[3], v[4], v[5]]);
    // vec3 v = normalize(frame.camera_pos.xyz - v_world);
    let cam = frame.camera_pos;
    let to_eye = normalize([cam[0] - v[0], cam[1] - v[1], cam[2] - v[2]]);
    // vec3 r = reflect(-v, n);
    let r = reflect([-to_eye[0], -to_eye[1], -to_eye[2]], n);
    let c = if push.mode[0] == ENV_CUBE {
        // c = texture(sky_cube, r).rgb;
        cube.texture(r)
    } else {
        // vec3 e = mat3(pc.view) * r;
        let e = mat3_mul_vec3(&mat3_from_mat4(&push.view), r);
        // c = texture(sphere_map, uv).rgb;
        sphere.texture(sphere_map_uv(e))
    };
    [c[0], c[1], c[2], 1.0]
}

/// The mirror pipeline's fragment stage on the reference rasteriser, with the sRGB
/// attachment's store.
pub struct EnvShader<'a> {
    /// The frame block.
    pub frame: &'a FrameData,
    /// The push constants of this draw.
    pub push: EnvPush,
    /// The bound cube map.
    pub cube: &'a SkyCube,
    /// The bound sphere map.
    pub sphere: &'a SphereMap,
}

impl FragmentShader<VARYINGS> for EnvShader<'_> {
    const USES_FRAG_COORD: bool = false;
    #[inline(always)]
    fn shade(&self, f: &Fragment<VARYINGS>) -> Option<[f32; 4]> {
        let c = fragment(self.frame, &self.push, self.cube, self.sphere, &f.varyings);
        // The attachment's sRGB encoding as llvmpipe stores it; k / 255 converts back to
        // exactly k in the reference's unorm8 store.
        let e = srgb::store4([c[0], c[1], c[2], 0.0]).map(|k| k as f32 / 255.0);
        Some([e[0], e[1], e[2], c[3]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sphere map's formula puts every direction inside the disc of radius 0.5
    /// around (0.5, 0.5): straight back at the eye in the centre, sideways on a circle
    /// of radius 0.5 / sqrt(2), and away from the eye towards the rim.
    #[test]
    fn sphere_map_uv_covers_the_disc() {
        let c = sphere_map_uv([0.0, 0.0, 1.0]);
        assert_eq!(c, [0.5, 0.5]);
        let right = sphere_map_uv([1.0, 0.0, 0.0]);
        assert!(
            (right[0] - (0.5 + 0.5 / 2f32.sqrt())).abs() < 1e-6,
            "{right:?}"
        );
        let up = sphere_map_uv([0.0, 1.0, 0.0]);
        assert!(up[1] < 0.5, "up is towards the image's first row: {up:?}");
        let back = sphere_map_uv([0.0, 0.01, -(1.0f32 - 1e-4).sqrt()]);
        let r = ((back[0] - 0.5).powi(2) + (back[1] - 0.5).powi(2)).sqrt();
        assert!(r > 0.49 && r <= 0.5, "{r}");
        assert!(sphere_map_uv([0.0, 0.0, -1.0])
            .iter()
            .all(|x| x.is_finite()));
    }

    #[test]
    fn reflect_mirrors_about_the_normal() {
        assert_eq!(reflect([1.0, -1.0, 0.0], [0.0, 1.0, 0.0]), [1.0, 1.0, 0.0]);
    }
}
