//! The Phong pass's effects (`techniques/shaders/phong_fx.glsl`, set 2): shadow maps, environment
//! reflections and light maps, as the Rust side fills their block and as the twin of
//! [`crate::phong::twin::fragment`] evaluates them. Which effects a variant of `phong.frag` has
//! (its [`crate::phong::Effects`] key) is which fields of [`Fx`] are `Some`.

use crate::phong::twin::BoundTexture;
use crate::sky::twin::SkyCube;
use reference::gpu_math::{mat4_mul_vec4, max, min};
use reference::shadow::{DepthTexture, ShadowSampler};
use reference::texture::cube_texel_nearest_lavapipe;

/// `uniform Effects` (set 2, binding 0; 112 bytes, std140).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FxData {
    /// The 2D shadow map's light clip from world, column-major (depth in [0, 1]).
    pub shadow_matrix: [[f32; 4]; 4],
    /// x: the light (index into the frame's lights) with the 2D map, y: the light with
    /// the cube map (-1: none); z: PCF radius r ((2r + 1)² comparisons).
    pub lights: [i32; 4],
    /// x: 1 / the 2D map's size; y, z: the cube faces' depth `A + B / major axis`.
    pub shadow: [f32; 4],
    /// x: scale of the light map's texels (they store light / scale).
    pub lightmap: [f32; 4],
}

impl Default for FxData {
    fn default() -> Self {
        FxData {
            shadow_matrix: [[0.0; 4]; 4],
            lights: [-1, -1, 0, 0],
            shadow: [0.0; 4],
            lightmap: [1.0, 0.0, 0.0, 0.0],
        }
    }
}

/// A cube shadow map as the sampler reads it: six faces (+X, -X, +Y, -Y, +Z, -Z), each
/// `size` x `size` depths (`D16_UNORM` codes converted as lavapipe does,
/// `reference::shadow::d16_to_float_lavapipe`), rows top to bottom.
#[derive(Debug, Clone, Default)]
pub struct DepthCube {
    /// Texels along a side.
    pub size: u32,
    /// The faces' depths.
    pub faces: [Vec<f32>; 6],
}

impl DepthCube {
    /// `texture(samplerCubeShadow, vec4(d, z))` with a NEAREST, LESS_OR_EQUAL comparison
    /// sampler on a unorm depth format: the texel lavapipe picks
    /// ([`cube_texel_nearest_lavapipe`]), the reference clamped to [0, 1] as for 2D maps
    /// (`reference::shadow`), then `z <= texel` as 1 or 0.
    pub fn compare(&self, d: [f32; 3], z: f32) -> f32 {
        let (face, x, y) = cube_texel_nearest_lavapipe(d, self.size);
        let t = self.faces[face][(y * self.size + x) as usize];
        let z = max(min(z, 1.0), 0.0);
        if z <= t {
            1.0
        } else {
            0.0
        }
    }
}

/// The effects a Phong variant has, bound: each `Some` is a `#define` of the variant.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fx<'a> {
    /// `uniform Effects`.
    pub data: FxData,
    /// `FX_SHADOW_2D`: the 2D shadow map and its comparison sampler.
    pub shadow_map: Option<(&'a DepthTexture, ShadowSampler)>,
    /// `FX_SHADOW_CUBE`: the point light's cube shadow map.
    pub shadow_cube: Option<&'a DepthCube>,
    /// `FX_ENV`: the environment cube map (sRGB, NEAREST).
    pub env: Option<&'a SkyCube>,
    /// `FX_LIGHTMAP`: the light-map atlas (linear RGBA8, sampled at uv set 1).
    pub light_map: Option<BoundTexture<'a>>,
}

impl Fx<'_> {
    /// No effects: the plain `phong.frag`.
    pub const NONE: Fx<'static> = Fx {
        data: FxData {
            shadow_matrix: [[0.0; 4]; 4],
            lights: [-1, -1, 0, 0],
            shadow: [0.0; 4],
            lightmap: [1.0, 0.0, 0.0, 0.0],
        },
        shadow_map: None,
        shadow_cube: None,
        env: None,
        light_map: None,
    };

    /// Twin of `shadow_2d`: percentage-closer filtering over (2r + 1)² taps one texel
    /// apart; 1 (lit) outside the light's frustum.
    #[inline(always)]
    pub fn shadow_2d(&self, world: [f32; 3]) -> f32 {
        let Some((map, sampler)) = self.shadow_map else {
            return 1.0;
        };
        let p = mat4_mul_vec4(
            &self.data.shadow_matrix,
            [world[0], world[1], world[2], 1.0],
        );
        if p[3] <= 0.0 {
            return 1.0;
        }
        let c = [p[0] / p[3], p[1] / p[3], p[2] / p[3]];
        if c[0].abs() > 1.0 || c[1].abs() > 1.0 || c[2] > 1.0 {
            return 1.0;
        }
        let uv = [c[0] * 0.5 + 0.5, c[1] * 0.5 + 0.5];
        let r = self.data.lights[2];
        let texel = self.data.shadow[0];
        let mut sum = 0.0f32;
        for y in -r..=r {
            for x in -r..=r {
                let tap = [uv[0] + x as f32 * texel, uv[1] + y as f32 * texel];
                sum += map.sample_compare_lavapipe(tap, c[2], &sampler);
            }
        }
        let taps = (2 * r + 1) as f32;
        sum / (taps * taps)
    }

    /// Twin of `shadow_cube`: the perspective depth of `d` (from the light) in the face
    /// that sees it, compared with the stored depth.
    #[inline(always)]
    pub fn shadow_cube(&self, d: [f32; 3]) -> f32 {
        let Some(cube) = self.shadow_cube else {
            return 1.0;
        };
        let a = [d[0].abs(), d[1].abs(), d[2].abs()];
        let major = max(a[0], max(a[1], a[2]));
        let z = min(self.data.shadow[1] + self.data.shadow[2] / major, 1.0);
        cube.compare(d, z)
    }
}

/// Twin of `shadow.vert`: the clip position of object-space `p`.
#[inline(always)]
pub fn shadow_vertex(clip_from_object: &[[f32; 4]; 4], p: [f32; 3]) -> [f32; 4] {
    mat4_mul_vec4(clip_from_object, [p[0], p[1], p[2], 1.0])
}

/// Push constants of `shadow.vert` (64 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowPush {
    /// The light's clip from object, column-major.
    pub clip_from_object: [[f32; 4]; 4],
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    #[test]
    fn fx_block_matches_std140() {
        assert_eq!(offset_of!(FxData, lights), 64);
        assert_eq!(offset_of!(FxData, shadow), 80);
        assert_eq!(offset_of!(FxData, lightmap), 96);
        assert_eq!(size_of::<FxData>(), 112);
    }
}
