//! Small things the device tests share: push-constant layouts of the test shaders and a
//! nearest-neighbour sampler.

use engine::descriptors::{DescriptorSetLayout, Sampler};
use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
use engine::{vk, Context};

/// Push constants of `checker.frag`: two colours and the cell size in pixels.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CheckerPush {
    /// Colour of even cells.
    pub a: [f32; 4],
    /// Colour of odd cells.
    pub b: [f32; 4],
    /// Cell size in pixels.
    pub cell: f32,
    /// std430 padding.
    pub _pad: [f32; 3],
}

impl CheckerPush {
    /// Cells of `cell` pixels alternating `a` and `b`.
    pub fn new(a: [f32; 4], b: [f32; 4], cell: f32) -> Self {
        Self {
            a,
            b,
            cell,
            _pad: [0.0; 3],
        }
    }
}

/// Push constants of `flat.vert` / `flat.frag`: three clip-space positions and a colour.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FlatPush {
    /// Clip-space positions (w is ignored by `flat.vert`).
    pub positions: [[f32; 4]; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

impl FlatPush {
    /// A triangle covering the whole viewport at depth `z`.
    pub fn fullscreen(z: f32, color: [f32; 4]) -> Self {
        let positions = [
            [-1.0, -1.0, z, 0.0],
            [3.0, -1.0, z, 0.0],
            [-1.0, 3.0, z, 0.0],
        ];
        FlatPush { positions, color }
    }
}

/// The stages that read [`FlatPush`].
pub const FLAT_STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// A nearest-neighbour, clamp-to-edge sampler.
pub fn nearest_sampler(ctx: &Context) -> Sampler {
    Sampler::new(
        ctx,
        "nearest",
        vk::Filter::NEAREST,
        vk::SamplerAddressMode::CLAMP_TO_EDGE,
    )
    .expect("sampler")
}

/// A full-screen pass with `invert.frag` (writes `1 - texel` of the sampled binding 0)
/// rendering to `format`, with its set layout.
pub fn invert_pipeline(
    ctx: &Context,
    name: &str,
    format: vk::Format,
) -> (DescriptorSetLayout, Pipeline) {
    let layout = DescriptorSetLayout::new(
        ctx,
        &format!("{name} set"),
        vk::ShaderStageFlags::FRAGMENT,
        &[(0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER)],
    )
    .expect("set layout");
    let vs = probekit::shaders::FULLSCREEN_VERT.words();
    let fs = crate::shaders::INVERT_FRAG.words();
    let mut d = GraphicsPipelineDesc::new(name, &vs, Some(&fs), format);
    d.set_layouts = vec![layout.raw];
    (
        layout,
        Pipeline::graphics(ctx, &d).expect("invert pipeline"),
    )
}
