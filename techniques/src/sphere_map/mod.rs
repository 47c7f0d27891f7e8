//! Sphere mapping: mirror spheres that reflect their surroundings either through a cube
//! map (by the world direction) or through a sphere map (one image, the picture of a
//! mirror ball, by the direction in the camera's eye space), on both backends:
//!
//! - [`sphere_map`] makes the sphere map of an environment for one camera rotation;
//! - [`MirrorPass`] draws mirror spheres on Vulkan (`techniques/shaders/envmap.*`);
//! - [`draw_mirrors_soft`] draws the same on the reference rasteriser with the twins
//!   ([`twin`]).

pub mod twin;

use crate::phong::{FrameData, DEPTH_FORMAT};
use anyhow::{anyhow, Result};
use engine::binding::{ShaderBind, UniformBuffer};
use engine::commands::RenderCommands;
use engine::descriptors::Sampler;
use engine::glam::{Mat3, Vec3};
use engine::graph::BufferHandle;
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::renderer::Pass;
use engine::resources::Image;
use engine::scene::gpu::{GpuPrimitive, GpuScene};
use engine::scene::Primitive;
use engine::{vk, Context};
use twin::{EnvPush, EnvShader, SphereMap};

/// The sphere map of an environment (`color`: a world direction, unit length, to RGBA8
/// sRGB bytes) for a camera whose view rotation (eye from world) is
/// `eye_from_world`: `size` x `size` RGBA8 sRGB texels, the picture of a mirror
/// ball seen from far away along the camera's -z. Texel (i, j) at u = (i + 0.5) / size,
/// v = (j + 0.5) / size is the ball's point with normal n = (2u - 1, 1 - 2v, nz),
/// nz = sqrt(1 - nx^2 - ny^2) (v = 0 is the image's first row, the ball's top); the eye
/// ray (0, 0, -1) reflects there to r = (2 nz nx, 2 nz ny, 2 nz^2 - 1), which the
/// fragment stage maps back with m = 2 |r + (0, 0, 1)| = 4 nz, u = r.x / m + 0.5,
/// v = -r.y / m + 0.5. Texels outside the disc get the colour of the rim's direction,
/// straight away from the eye (0, 0, -1), so filtering at the rim blends the right
/// colour.
pub fn sphere_map(size: u32, eye_from_world: Mat3, color: impl Fn(Vec3) -> [u8; 4]) -> Vec<u8> {
    let world_from_eye = eye_from_world.transpose();
    let mut out = Vec::with_capacity(4 * size as usize * size as usize);
    for j in 0..size {
        for i in 0..size {
            let nx = 2.0 * (i as f32 + 0.5) / size as f32 - 1.0;
            let ny = 1.0 - 2.0 * (j as f32 + 0.5) / size as f32;
            let r2 = nx * nx + ny * ny;
            let r = if r2 < 1.0 {
                let nz = (1.0 - r2).sqrt();
                Vec3::new(2.0 * nz * nx, 2.0 * nz * ny, 2.0 * nz * nz - 1.0)
            } else {
                Vec3::NEG_Z
            };
            out.extend_from_slice(&color((world_from_eye * r).normalize()));
        }
    }
    out
}

/// A clamp-to-edge sampler with one level and `filter` for both min and mag, as the
/// mirror pipeline samples its maps. NEAREST is what the twins reproduce exactly;
/// LINEAR on the sphere map they reproduce to within one step.
pub fn sampler(ctx: &Context, name: &str, filter: vk::Filter) -> Result<Sampler> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .max_lod(0.0);
    Ok(Sampler::with_info(ctx, name, &info)?)
}

/// The mirror pipeline on Vulkan: unit spheres moved and scaled by [`EnvPush`], back
/// faces culled, depth tested against [`DEPTH_FORMAT`]. Its layout is reflected from
/// `envmap.vert` and `envmap.frag`; set 0: the frame block (0), the cube map (1), the
/// sphere map (2).
pub struct MirrorPass {
    pipeline: Pipeline,
    samples: u32,
}

/// What one [`MirrorPass::record`] draws with, besides the frame block it declared.
#[derive(Clone, Copy)]
pub struct MirrorBindings<'a> {
    /// The environment cube map and its sampler.
    pub cube: (&'a Image, &'a Sampler),
    /// The sphere map and its sampler.
    pub sphere: (&'a Image, &'a Sampler),
    /// The scene holding the unit sphere.
    pub gpu: &'a GpuScene,
    /// The unit sphere's primitive in `gpu`.
    pub ball: GpuPrimitive,
}

/// The frame block as [`MirrorPass::declare`] declared it: the token
/// [`MirrorPass::record`] binds.
#[derive(Clone, Copy)]
pub struct MirrorReads {
    frame: UniformBuffer,
}

impl MirrorPass {
    /// The pipeline for `format` targets with `samples` per pixel.
    pub fn new(ctx: &Context, format: vk::Format, samples: u32) -> Result<MirrorPass> {
        let vs = crate::shaders::ENVMAP_VERT.words();
        let fs = crate::shaders::ENVMAP_FRAG.words();
        let name = format!("mirror {samples}x");
        let mut d = GraphicsPipelineDesc::reflected(&name, &vs, Some(&fs), format);
        engine::scene::gpu::set_vertex_layout(&mut d);
        // Position and normal only: the shader reads nothing else.
        d.vertex_attributes.retain(|a| a.location < 2);
        d.cull = vk::CullModeFlags::BACK;
        d.front_face = vk::FrontFace::COUNTER_CLOCKWISE;
        d.depth_format = Some(DEPTH_FORMAT);
        d.depth = Some(DepthState::default());
        d.samples = vk::SampleCountFlags::from_raw(samples);
        let pipeline = Pipeline::graphics(ctx, &d)?;
        Ok(MirrorPass { pipeline, samples })
    }

    /// Sample count the pipeline was built for.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Declares on `pass` that the mirrors read the frame block `frame`, in every stage
    /// the shaders read it.
    pub fn declare(&self, pass: &mut Pass<'_, '_>, frame: BufferHandle) -> Result<MirrorReads> {
        let stages = self
            .pipeline
            .reflection()
            .and_then(|r| r.set(0))
            .and_then(|s| s.binding(0))
            .map(|b| b.stages)
            .ok_or_else(|| {
                anyhow!(
                    "{}: no frame block at set 0 binding 0",
                    self.pipeline.name()
                )
            })?;
        Ok(MirrorReads {
            frame: pass.uniform_in(frame, stages)?,
        })
    }

    /// Records one mirror sphere per push constant block of `balls`.
    pub fn record(
        &self,
        cmd: &mut RenderCommands<'_>,
        reads: MirrorReads,
        bind: &MirrorBindings<'_>,
        balls: &[EnvPush],
    ) -> engine::Result<()> {
        let m = &self.pipeline;
        cmd.bind_graphics_pipeline(m);
        cmd.bind_set(
            m,
            0,
            &[
                ShaderBind::UniformBuffer(0, reads.frame),
                ShaderBind::Texture(1, bind.cube.0, bind.cube.1),
                ShaderBind::Texture(2, bind.sphere.0, bind.sphere.1),
            ],
        )?;
        cmd.bind_vertex_buffers(0, &[((&bind.gpu.vertices).into(), 0)])?;
        cmd.bind_index_buffer((&bind.gpu.indices).into(), 0, vk::IndexType::UINT32)?;
        // The push block's stages, as reflection merged them.
        let stages = m
            .push_ranges()
            .first()
            .map_or(vk::ShaderStageFlags::VERTEX, |r| r.stage_flags);
        let ball = bind.ball;
        for push in balls {
            cmd.push_constants(m, stages, 0, push)?;
            cmd.draw_indexed(ball.count, 1, ball.first_index, ball.first_vertex as i32, 0);
        }
        Ok(())
    }
}

/// The twin of [`MirrorPass::record`] on the reference rasteriser: each of `balls` drawn
/// from the unit sphere `ball` into `target` (back faces culled, depth test `Less`).
pub fn draw_mirrors_soft(
    target: &mut reference::Target,
    frame: &FrameData,
    balls: &[EnvPush],
    ball: &Primitive,
    cube: &crate::sky::twin::SkyCube,
    sphere: &SphereMap,
) -> Result<()> {
    use reference::{ClipVertex, CompareOp, CullMode, DepthState, FrontFace};
    let mut pipeline =
        reference::Pipeline::new(reference::Viewport::full(target.width(), target.height()));
    pipeline.samples = target.samples();
    pipeline.front_face = FrontFace::CounterClockwise;
    pipeline.cull = CullMode::Back;
    pipeline.depth = Some(DepthState {
        compare: CompareOp::Less,
        write: true,
    });
    for &push in balls {
        let vertices: Vec<ClipVertex<{ twin::VARYINGS }>> = ball
            .vertices
            .iter()
            .map(|v| {
                let out = twin::vertex(frame, &push, v.position, v.normal);
                ClipVertex::new(out.clip, out.varyings)
            })
            .collect();
        let shader = EnvShader {
            frame,
            push,
            cube,
            sphere,
        };
        reference::draw(
            target,
            &pipeline,
            &vertices,
            ball.indices.as_deref(),
            &shader,
        )?;
    }
    Ok(())
}
