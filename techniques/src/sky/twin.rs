//! The Rust twins of `techniques/shaders/skybox.vert` and `techniques/shaders/skybox.frag`, line for line: a
//! fullscreen triangle whose fragments look the sky up in a cube map along the view
//! direction through each pixel centre. The arithmetic is lavapipe's
//! (`reference::gpu_math`: unfused, `mat * vec` accumulated from the last column), and
//! the cube lookup reproduces lavapipe's face selection and NEAREST texel choice
//! (`reference::texture::cube_texel_nearest_lavapipe`), so both backends agree bit for bit
//! up to the sRGB store.

use crate::srgb;
use reference::gpu_math::mat4_mul_vec4;
use reference::raster::{Fragment, FragmentShader};
use reference::texture::cube_texel_nearest_lavapipe;

/// `SkyPush` of `techniques/shaders/skybox.frag` (std430 push constants, 80 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SkyPush {
    /// World direction from clip space: the inverse of projection times the view's
    /// rotation (no translation: the sky is infinitely far away). Column-major.
    pub inv_view_proj: [[f32; 4]; 4],
    /// xy: 2 / viewport width and height; zw unused.
    pub ndc_scale: [f32; 4],
}

/// A cube map of `R8G8B8A8_SRGB` faces as the sky pipeline samples it: NEAREST, one level.
#[derive(Debug, Clone)]
pub struct SkyCube {
    /// Face width and height in texels.
    pub size: u32,
    /// RGBA8 faces in Vulkan order +X, -X, +Y, -Y, +Z, -Z, first row t = 0.
    pub faces: [Vec<u8>; 6],
}

impl SkyCube {
    /// `texture(sky, d)` on lavapipe: the texel its cube lookup picks, decoded from sRGB
    /// as its texture unit decodes (`srgb::fetch`); alpha linear.
    pub fn texture(&self, d: [f32; 3]) -> [f32; 4] {
        let (face, x, y) = cube_texel_nearest_lavapipe(d, self.size);
        let i = 4 * (y as usize * self.size as usize + x as usize);
        let p = &self.faces[face][i..i + 4];
        [
            srgb::fetch(p[0]),
            srgb::fetch(p[1]),
            srgb::fetch(p[2]),
            p[3] as f32 / 255.0,
        ]
    }
}

/// `skybox.vert`: clip position of vertex `vertex_index` (0..3).
pub fn vertex(vertex_index: u32) -> [f32; 4] {
    let p = [((vertex_index << 1) & 2) as f32, (vertex_index & 2) as f32];
    [p[0] * 2.0 - 1.0, p[1] * 2.0 - 1.0, 0.0, 1.0]
}

/// `skybox.frag`: the linear colour of the fragment at `frag_coord` (pixel centre).
pub fn fragment(push: &SkyPush, sky: &SkyCube, frag_coord: [f32; 4]) -> [f32; 4] {
    // vec2 ndc = gl_FragCoord.xy * pc.ndc_scale.xy - 1.0;
    let ndc = [
        frag_coord[0] * push.ndc_scale[0] - 1.0,
        frag_coord[1] * push.ndc_scale[1] - 1.0,
    ];
    // vec4 dir = pc.inv_view_proj * vec4(ndc, 1.0, 1.0);
    let dir = mat4_mul_vec4(&push.inv_view_proj, [ndc[0], ndc[1], 1.0, 1.0]);
    // out_color = vec4(texture(sky, dir.xyz).rgb, 1.0);
    let c = sky.texture([dir[0], dir[1], dir[2]]);
    [c[0], c[1], c[2], 1.0]
}

/// The sky pipeline's fragment stage on the reference rasteriser, with the sRGB
/// attachment's store.
pub struct SkyShader<'a> {
    /// The push constants.
    pub push: SkyPush,
    /// The bound cube map.
    pub sky: &'a SkyCube,
}

impl FragmentShader<0> for SkyShader<'_> {
    const USES_VARYINGS: bool = false;
    #[inline(always)]
    fn shade(&self, f: &Fragment<0>) -> Option<[f32; 4]> {
        let c = fragment(&self.push, self.sky, f.frag_coord);
        // The attachment's sRGB encoding as llvmpipe stores it; k / 255 converts back to
        // exactly k in the reference's unorm8 store.
        let e = srgb::store4([c[0], c[1], c[2], 0.0]).map(|k| k as f32 / 255.0);
        Some([e[0], e[1], e[2], c[3]])
    }
}
