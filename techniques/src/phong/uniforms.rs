//! Uniform blocks of the Phong pass. Mirrors `techniques/shaders/phong.glsl` field for field; the
//! layout tests below pin the std140 offsets that GLSL gives those blocks.

/// Lights the frame block holds (`MAX_LIGHTS` in phong.glsl).
pub const MAX_LIGHTS: usize = 8;

/// Light kinds as stored in [`LightData::position`]`[3]`.
pub mod light_kind {
    /// Parallel light along `direction`.
    pub const DIRECTIONAL: f32 = 0.0;
    /// Point light at `position`.
    pub const POINT: f32 = 1.0;
    /// Spot light at `position` along `direction`.
    pub const SPOT: f32 = 2.0;
}

/// `struct Light` (64 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightData {
    /// xyz: world position (point, spot); w: kind ([`light_kind`]).
    pub position: [f32; 4],
    /// xyz: unit direction the light travels (directional, spot); w: range, 0 for none.
    pub direction: [f32; 4],
    /// rgb: colour times intensity.
    pub color: [f32; 4],
    /// x: cos(outer cone angle); y: 1 / (cos(inner) - cos(outer)).
    pub cone: [f32; 4],
}

/// `uniform Frame` (set 0, binding 0; 624 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameData {
    /// Clip from world, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// xyz: eye position in world space.
    pub camera_pos: [f32; 4],
    /// rgb: ambient light.
    pub ambient: [f32; 4],
    /// x: number of lights in use (at most [`MAX_LIGHTS`]).
    pub counts: [u32; 4],
    /// The lights.
    pub lights: [LightData; MAX_LIGHTS],
}

impl Default for FrameData {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

/// Push constants `Draw` (128 bytes, the minimum every device allows).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DrawPush {
    /// World from object, column-major.
    pub model: [[f32; 4]; 4],
    /// Inverse transpose of `model` (its upper 3x3 transforms normals).
    pub normal: [[f32; 4]; 4],
}

/// `uniform Material` (set 1, binding 0; 80 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialData {
    /// Diffuse reflectance and alpha.
    pub diffuse: [f32; 4],
    /// x: specular, y: shininess, z: normal-map scale, w: alpha cutoff (0: none).
    pub params: [f32; 4],
    /// rgb: emitted colour; a: reflectivity (environment map, where the pass has one).
    pub emissive: [f32; 4],
    /// x: base texture on, y: normal map on, z: base uv set, w: normal uv set.
    pub flags: [u32; 4],
    /// x: unlit (`KHR_materials_unlit`: the base colour is the output); y: light mapped
    /// (where the pass has a light map).
    pub options: [u32; 4],
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    #[test]
    fn layouts_match_std140() {
        assert_eq!(size_of::<LightData>(), 64);
        assert_eq!(offset_of!(FrameData, camera_pos), 64);
        assert_eq!(offset_of!(FrameData, ambient), 80);
        assert_eq!(offset_of!(FrameData, counts), 96);
        assert_eq!(offset_of!(FrameData, lights), 112);
        assert_eq!(size_of::<FrameData>(), 112 + 8 * 64);
        assert_eq!(size_of::<DrawPush>(), 128);
        assert_eq!(size_of::<MaterialData>(), 80);
    }
}
