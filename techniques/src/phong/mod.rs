//! The Blinn-Phong scene pass with its effects, on both backends:
//!
//! - [`frame_data`] turns a [`View`] and placed lights into the frame block
//!   ([`FrameData`]) that both backends read, computed once on the CPU;
//! - [`PhongPass`] + [`VkScene`] record the pass on Vulkan (`techniques/shaders/phong*`):
//!   one pipeline per (sample count, culling), materials as static descriptor sets, the
//!   frame block per frame slot; [`Effects`] is the pipeline key that picks the variant
//!   of `phong.frag` (shadow maps, environment reflections, light maps) among those
//!   [`variants`] lists, and [`VkFx`] binds its resources;
//! - [`SoftScene`] draws the same draws on the reference rasteriser with the Rust twins
//!   ([`twin`], [`fx`]); [`uniforms`] holds the blocks both read.

use crate::shaders::{self, Shader};
use anyhow::{anyhow, Context as _, Result};
use engine::commands::{Bind, RenderCommands};
use engine::descriptors::{Binding, DescriptorSet, DescriptorSetLayout, Sampler};
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3};
use engine::graph::{AccessType, BufferHandle, ShaderStage};
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::resources::Buffer;
use engine::scene::gpu::{GpuScene, TextureUse};
use engine::scene::{DrawItem, LightKind, Material, Scene};
use engine::{vk, Context};
use std::collections::HashMap;
use uniforms::light_kind;

pub mod fx;
pub mod twin;
pub mod uniforms;
pub mod variants;

pub use crate::view::{default_lights, scene_lights, vulkan_projection, SceneLight, View};
pub use uniforms::{DrawPush, FrameData, LightData, MaterialData, MAX_LIGHTS};

/// Colour format of every scene target: linear shading, sRGB encoding on store.
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
/// Depth format of the Phong pipelines (the reference's `D32Float`).
pub const DEPTH_FORMAT: vk::Format = crate::msaa::DEFAULT_DEPTH_FORMAT;

/// The frame block: camera, ambient light and up to [`MAX_LIGHTS`] lights (more is an
/// error, so nothing is dropped silently).
pub fn frame_data(view: &View, ambient: [f32; 3], lights: &[SceneLight]) -> Result<FrameData> {
    if lights.len() > MAX_LIGHTS {
        return Err(anyhow!(
            "{} lights; the Phong pass takes at most {MAX_LIGHTS}",
            lights.len()
        ));
    }
    let mut f = FrameData {
        view_proj: view.view_proj().to_cols_array_2d(),
        camera_pos: view.eye.extend(1.0).to_array(),
        ambient: [ambient[0], ambient[1], ambient[2], 0.0],
        counts: [lights.len() as u32, 0, 0, 0],
        ..FrameData::default()
    };
    for (out, l) in f.lights.iter_mut().zip(lights) {
        let pos = l.world.w_axis.truncate();
        let dir = l.world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let (kind, cone) = match l.light.kind {
            LightKind::Directional => (light_kind::DIRECTIONAL, [0.0, 0.0]),
            LightKind::Point => (light_kind::POINT, [0.0, 0.0]),
            LightKind::Spot {
                inner_cone,
                outer_cone,
            } => {
                let (ci, co) = (inner_cone.cos(), outer_cone.cos());
                (light_kind::SPOT, [co, 1.0 / (ci - co).max(1e-4)])
            }
        };
        let c = l.light.color;
        let k = l.light.intensity;
        *out = LightData {
            position: [pos.x, pos.y, pos.z, kind],
            direction: [dir.x, dir.y, dir.z, l.light.range.unwrap_or(0.0)],
            color: [c[0] * k, c[1] * k, c[2] * k, 0.0],
            cone: [cone[0], cone[1], 0.0, 0.0],
        };
    }
    Ok(f)
}

/// Push constants for a draw with world transform `world`.
pub fn draw_push(world: Mat4) -> DrawPush {
    DrawPush {
        model: world.to_cols_array_2d(),
        normal: world.inverse().transpose().to_cols_array_2d(),
    }
}

/// What the Phong pass reads of a material beyond glTF's properties: set by the
/// application per material index ([`VkScene::upload_with`], [`SoftScene::with_surfaces`]),
/// so the engine's [`Material`] stays the glTF one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Surface {
    /// Mirror reflection of the environment map blended over the lit colour, in [0, 1]
    /// (where the pass has one: [`Effects::env`]).
    pub reflectivity: f32,
    /// Lit by a baked light map (uv set 1) instead of the lights, where the pass has one
    /// ([`Effects::light_map`]).
    pub light_mapped: bool,
}

impl Surface {
    /// The surface of material `material` in `surfaces` (indexed by material; the
    /// default for materials past its end and for the default material, `None`).
    pub fn of(surfaces: &[Surface], material: Option<usize>) -> Surface {
        material
            .and_then(|m| surfaces.get(m))
            .copied()
            .unwrap_or_default()
    }
}

/// The material block for `material` (the glTF default when `None`) via
/// [`Material::phong`], with `surface`'s Phong-only properties; `normal_maps` off ignores
/// normal textures (`--no-normal-map`).
pub fn material_data(
    material: Option<&Material>,
    surface: Surface,
    normal_maps: bool,
) -> MaterialData {
    let default = Material::default();
    let m = material.unwrap_or(&default);
    let p = m.phong();
    let cutoff = match m.alpha_mode {
        engine::scene::AlphaMode::Mask(c) => c.max(1e-6),
        _ => 0.0,
    };
    let normal = m.normal_texture.filter(|_| normal_maps);
    MaterialData {
        diffuse: p.diffuse,
        params: [p.specular, p.shininess, m.normal_scale, cutoff],
        emissive: [
            p.emissive[0],
            p.emissive[1],
            p.emissive[2],
            surface.reflectivity.clamp(0.0, 1.0),
        ],
        flags: [
            m.base_color_texture.is_some() as u32,
            normal.is_some() as u32,
            m.base_color_texture.map_or(0, |t| t.tex_coord.min(1)),
            normal.map_or(0, |t| t.tex_coord.min(1)),
        ],
        options: [m.unlit as u32, surface.light_mapped as u32, 0, 0],
    }
}

/// Whether a draw culls back faces (single-sided materials do).
fn culls(scene: &Scene, item: &DrawItem) -> bool {
    let p = &scene.meshes[item.mesh].primitives[item.primitive];
    p.material
        .and_then(|m| scene.materials.get(m))
        .is_none_or(|m| !m.double_sided)
}

// ---------------------------------------------------------------------------------------
// Vulkan

/// Pipelines and layouts of the Phong pass.
pub struct PhongPass {
    frame_layout: DescriptorSetLayout,
    material_layout: DescriptorSetLayout,
    fx_layout: Option<DescriptorSetLayout>,
    effects: Effects,
    depth_format: vk::Format,
    pipelines: HashMap<(u32, bool), Pipeline>,
}

fn material_bindings() -> [(u32, vk::DescriptorType); 3] {
    [
        (0, vk::DescriptorType::UNIFORM_BUFFER),
        (1, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
        (2, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
    ]
}

const STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// The key of a Phong pipeline: which effects of `techniques/shaders/phong_fx.glsl` it
/// has. Each is a define `phong.frag` is compiled with, and a binding of its set 2; only
/// the combinations in [`variants::VARIANTS`] are built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Effects {
    /// `FX_SHADOW_2D`: one spot or directional light's 2D shadow map, with PCF.
    pub shadow_2d: bool,
    /// `FX_SHADOW_CUBE`: one point light's cube shadow map.
    pub shadow_cube: bool,
    /// `FX_ENV`: reflections of an environment cube map.
    pub env: bool,
    /// `FX_LIGHTMAP`: baked light maps on light-mapped materials.
    pub light_map: bool,
}

impl Effects {
    /// None: plain `phong.frag`.
    pub const NONE: Effects = Effects {
        shadow_2d: false,
        shadow_cube: false,
        env: false,
        light_map: false,
    };

    /// The defines of these effects, in the order the variant table writes them.
    pub fn defines(self) -> Vec<&'static str> {
        [
            (self.shadow_2d, "FX_SHADOW_2D"),
            (self.shadow_cube, "FX_SHADOW_CUBE"),
            (self.env, "FX_ENV"),
            (self.light_map, "FX_LIGHTMAP"),
        ]
        .into_iter()
        .filter_map(|(on, define)| on.then_some(define))
        .collect()
    }

    /// The fragment shader variant with exactly these effects, or an error naming them
    /// when [`variants::VARIANTS`] does not build that combination.
    pub fn shader(self) -> Result<Shader> {
        let defines = self.defines();
        shaders::PHONG_FRAG_VARIANTS
            .iter()
            .find(|s| s.defines == defines.as_slice())
            .copied()
            .ok_or_else(|| {
                anyhow!(
                    "no Phong variant has the effects {self:?} (defines [{}]); \
                     techniques/src/phong/variants.rs lists those that are built",
                    defines.join(" ")
                )
            })
    }

    /// Set 2's bindings for these effects (none when there are none).
    fn bindings(self) -> Vec<(u32, vk::DescriptorType)> {
        let sampler = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let mut b = Vec::new();
        if self == Effects::NONE {
            return b;
        }
        b.push((0, vk::DescriptorType::UNIFORM_BUFFER));
        for (on, binding) in [
            (self.shadow_2d, 1),
            (self.shadow_cube, 2),
            (self.env, 3),
            (self.light_map, 4),
        ] {
            if on {
                b.push((binding, sampler));
            }
        }
        b
    }
}

/// The effects' resources for one frame, bound as set 2 (what a Vulkan pass declared:
/// the block as `Uniform`, the maps as `Sampled`).
#[derive(Clone, Copy)]
pub struct VkFx<'a> {
    /// The `Effects` block ([`add_block_pass`] with a [`crate::phong::fx::FxData`]).
    pub block: BufferHandle,
    /// The 2D shadow map and its comparison sampler.
    pub shadow_map: Option<(engine::graph::ImageHandle, &'a Sampler)>,
    /// The cube shadow map and its comparison sampler.
    pub shadow_cube: Option<(engine::graph::ImageHandle, &'a Sampler)>,
    /// The environment cube map.
    pub env: Option<(engine::graph::ImageHandle, &'a Sampler)>,
    /// The light-map atlas (a static texture).
    pub light_map: Option<(&'a engine::resources::Image, &'a Sampler)>,
}

impl VkFx<'_> {
    fn binds(&self, effects: Effects) -> engine::Result<Vec<Bind<'_>>> {
        let missing = |what: &str| {
            engine::EngineError::InvalidArgument(format!(
                "the Phong variant {} needs {what}, which the frame did not bind",
                effects.shader().map_or("?".into(), |s| s.label())
            ))
        };
        let mut b = vec![Bind::UniformBuffer(0, self.block)];
        if effects.shadow_2d {
            let (i, s) = self.shadow_map.ok_or_else(|| missing("a 2D shadow map"))?;
            b.push(Bind::Sampled(1, i, s));
        }
        if effects.shadow_cube {
            let (i, s) = self
                .shadow_cube
                .ok_or_else(|| missing("a cube shadow map"))?;
            b.push(Bind::Sampled(2, i, s));
        }
        if effects.env {
            let (i, s) = self.env.ok_or_else(|| missing("an environment map"))?;
            b.push(Bind::Sampled(3, i, s));
        }
        if effects.light_map {
            let (i, s) = self.light_map.ok_or_else(|| missing("a light map"))?;
            b.push(Bind::Texture(4, i, s));
        }
        Ok(b)
    }
}

impl PhongPass {
    /// The effects its fragment variant has.
    pub fn effects(&self) -> Effects {
        self.effects
    }

    /// The depth format its pipelines test against.
    pub fn depth_format(&self) -> vk::Format {
        self.depth_format
    }

    /// Builds the pipelines for `color_format` targets with each of `sample_counts`
    /// samples, with and without back-face culling.
    pub fn new(
        ctx: &Context,
        color_format: vk::Format,
        sample_counts: &[u32],
    ) -> Result<PhongPass> {
        Self::with_effects(
            ctx,
            color_format,
            sample_counts,
            Effects::NONE,
            vk::FrontFace::COUNTER_CLOCKWISE,
        )
    }

    /// As [`PhongPass::new`], with `effects` and `front_face` as the winding of front
    /// faces: `CLOCKWISE` for cube-map faces, whose projection mirrors the image (see
    /// `crate::shadow::cube_face_matrix`).
    pub fn with_effects(
        ctx: &Context,
        color_format: vk::Format,
        sample_counts: &[u32],
        effects: Effects,
        front_face: vk::FrontFace,
    ) -> Result<PhongPass> {
        let formats = (color_format, DEPTH_FORMAT);
        Self::with_formats(ctx, formats, sample_counts, effects, front_face)
    }

    /// As [`PhongPass::with_effects`] for `(colour, depth)` formats: the depth format is
    /// the scene pass's ([`crate::msaa::Target::depth_format`]).
    pub fn with_formats(
        ctx: &Context,
        (color_format, depth_format): (vk::Format, vk::Format),
        sample_counts: &[u32],
        effects: Effects,
        front_face: vk::FrontFace,
    ) -> Result<PhongPass> {
        let frame_layout = DescriptorSetLayout::new(
            ctx,
            "phong frame",
            STAGES,
            &[(0, vk::DescriptorType::UNIFORM_BUFFER)],
        )?;
        let material_layout =
            DescriptorSetLayout::new(ctx, "phong material", STAGES, &material_bindings())?;
        let fx_layout = (effects != Effects::NONE)
            .then(|| {
                DescriptorSetLayout::new(
                    ctx,
                    "phong effects",
                    vk::ShaderStageFlags::FRAGMENT,
                    &effects.bindings(),
                )
            })
            .transpose()?;
        let vs = shaders::PHONG_VERT.words();
        let fs_shader = effects.shader()?;
        let fs = fs_shader.words();
        let mut pipelines = HashMap::new();
        for &samples in sample_counts {
            for cull in [false, true] {
                let mut d = GraphicsPipelineDesc::new("phong", &vs, Some(&fs), color_format);
                engine::scene::gpu::set_vertex_layout(&mut d);
                d.cull = if cull {
                    vk::CullModeFlags::BACK
                } else {
                    vk::CullModeFlags::NONE
                };
                d.front_face = front_face;
                d.depth_format = Some(depth_format);
                d.depth = Some(DepthState::default());
                d.samples = vk::SampleCountFlags::from_raw(samples);
                d.set_layouts = vec![frame_layout.raw, material_layout.raw];
                if let Some(l) = &fx_layout {
                    d.set_layouts.push(l.raw);
                }
                d.push_constants = vec![vk::PushConstantRange::default()
                    .stage_flags(vk::ShaderStageFlags::VERTEX)
                    .size(std::mem::size_of::<DrawPush>() as u32)];
                let name = format!(
                    "{} {samples}x{}",
                    fs_shader.label(),
                    if cull { " cull" } else { "" }
                );
                d.name = &name;
                pipelines.insert((samples, cull), Pipeline::graphics(ctx, &d)?);
            }
        }
        Ok(PhongPass {
            frame_layout,
            material_layout,
            fx_layout,
            effects,
            depth_format,
            pipelines,
        })
    }

    fn pipeline(&self, samples: u32, cull: bool) -> Result<&Pipeline> {
        self.pipelines
            .get(&(samples, cull))
            .ok_or_else(|| anyhow!("no Phong pipeline for {samples} samples"))
    }
}

/// A scene on the device: geometry, textures and one descriptor set per material (plus
/// one for the default material).
pub struct VkScene {
    /// Buffers and textures.
    pub gpu: GpuScene,
    materials: Vec<(Buffer, DescriptorSet)>,
}

impl VkScene {
    /// Uploads `scene`; `normal_maps` off binds no normal map (`--no-normal-map`). Every
    /// material has the default [`Surface`] (no reflection, not light-mapped).
    pub fn upload(ctx: &Context, scene: &Scene, normal_maps: bool) -> Result<VkScene> {
        Self::upload_with(ctx, scene, normal_maps, &[])
    }

    /// [`VkScene::upload`] with `surfaces[i]` as material `i`'s [`Surface`] (see
    /// [`Surface::of`]).
    pub fn upload_with(
        ctx: &Context,
        scene: &Scene,
        normal_maps: bool,
        surfaces: &[Surface],
    ) -> Result<VkScene> {
        let gpu =
            GpuScene::upload(ctx, scene).with_context(|| format!("uploading {}", scene.source))?;
        let mut materials = Vec::new();
        let all: Vec<Option<&Material>> = scene
            .materials
            .iter()
            .map(Some)
            .chain(std::iter::once(None))
            .collect();
        for (i, m) in all.into_iter().enumerate() {
            let surface = Surface::of(surfaces, m.map(|_| i));
            let data = material_data(m, surface, normal_maps);
            let ubo = Buffer::with_data(
                ctx,
                &format!("material {i}"),
                bytemuck::bytes_of(&data),
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            )?;
            let base = gpu.texture(
                scene,
                m.and_then(|m| m.base_color_texture).map(|t| t.texture),
                TextureUse::Color,
            );
            let normal = gpu.texture(
                scene,
                m.and_then(|m| m.normal_texture)
                    .filter(|_| normal_maps)
                    .map(|t| t.texture),
                TextureUse::Data,
            );
            let set = DescriptorSet::new(
                ctx,
                &format!("material {i}"),
                STAGES,
                &[
                    Binding::Uniform(&ubo),
                    Binding::sampled(base.0, base.1),
                    Binding::sampled(normal.0, normal.1),
                ],
            )?;
            materials.push((ubo, set));
        }
        Ok(VkScene { gpu, materials })
    }
}

/// Adds the pass that writes this frame's block into a transient graph buffer
/// (`vkCmdUpdateBuffer`: the bytes travel in the command buffer, so frames in flight
/// never share a block) and returns the buffer, for the Phong pass to read as `Uniform`.
pub fn add_frame_block_pass(
    graph: &mut Graph<'_>,
    name: &str,
    data: FrameData,
) -> Result<BufferHandle> {
    add_block_pass(graph, name, data)
}

/// [`add_frame_block_pass`] for any uniform block (the effects block, ...).
pub fn add_block_pass<T: bytemuck::Pod>(
    graph: &mut Graph<'_>,
    name: &str,
    data: T,
) -> Result<BufferHandle> {
    let block = graph.create_buffer(name, std::mem::size_of::<T>() as u64);
    let mut pass = graph.add_pass(&format!("{name} upload"));
    let block = pass.write_buffer(block, AccessType::TransferDst)?;
    pass.record(move |cmd| cmd.update_buffer(block, bytemuck::bytes_of(&data)));
    Ok(block)
}

/// Declares that the current pass reads `block` as the Phong pass's frame block.
pub fn read_frame_block(
    pass: &mut engine::renderer::Pass<'_, '_>,
    block: BufferHandle,
) -> Result<()> {
    pass.read_buffer(block, AccessType::Uniform(ShaderStage::Vertex))?;
    pass.read_buffer(block, AccessType::Uniform(ShaderStage::Fragment))?;
    Ok(())
}

/// A material whose base-colour texture is an image rendered earlier in the same frame
/// (render to texture): the pass that draws with it declares `image` sampled, and the
/// material's set is built per frame with the graph's view and layout.
#[derive(Clone, Copy)]
pub struct LiveTexture<'a> {
    /// The material (index into `Scene::materials`).
    pub material: usize,
    /// The graph image, as the reading pass declared it.
    pub image: engine::graph::ImageHandle,
    /// How to sample it.
    pub sampler: &'a engine::descriptors::Sampler,
}

/// Records every draw of `items` with the Phong pipelines for `samples`; `live` replaces
/// one material's base-colour texture with a graph image.
#[allow(clippy::too_many_arguments)]
pub fn record_scene(
    cmd: &mut RenderCommands<'_>,
    pass: &PhongPass,
    vk_scene: &VkScene,
    scene: &Scene,
    frame: BufferHandle,
    items: &[DrawItem],
    samples: u32,
    live: Option<LiveTexture<'_>>,
) -> engine::Result<()> {
    record_scene_fx(
        cmd, pass, vk_scene, scene, frame, items, samples, live, None,
    )
}

/// [`record_scene`] with the effects set (set 2) of a pass made with
/// [`PhongPass::with_effects`].
#[allow(clippy::too_many_arguments)]
pub fn record_scene_fx(
    cmd: &mut RenderCommands<'_>,
    pass: &PhongPass,
    vk_scene: &VkScene,
    scene: &Scene,
    frame: BufferHandle,
    items: &[DrawItem],
    samples: u32,
    live: Option<LiveTexture<'_>>,
    fx: Option<&VkFx<'_>>,
) -> engine::Result<()> {
    let fx_binds = match (&pass.fx_layout, fx) {
        (None, _) => None,
        (Some(layout), Some(fx)) => Some((layout, fx.binds(pass.effects)?)),
        (Some(_), None) => {
            return Err(engine::EngineError::InvalidArgument(format!(
                "pass `{}`: the Phong variant {} needs its effects bound",
                cmd.pass_name(),
                pass.effects.shader().map_or("?".into(), |s| s.label())
            )))
        }
    };
    let mut bound: Option<(bool, Option<usize>)> = None;
    let default_material = vk_scene.materials.len() - 1;
    for item in items {
        let prim = &scene.meshes[item.mesh].primitives[item.primitive];
        let gp = vk_scene.gpu.primitives[item.mesh][item.primitive];
        let cull = culls(scene, item);
        let pipeline = pass
            .pipeline(samples, cull)
            .map_err(|e| engine::EngineError::InvalidArgument(e.to_string()))?;
        if bound.map(|b| b.0) != Some(cull) {
            cmd.bind_graphics_pipeline(pipeline);
            cmd.bind_resources(
                pipeline,
                0,
                &pass.frame_layout,
                &[Bind::UniformBuffer(0, frame)],
            )?;
            cmd.bind_vertex_buffers(0, &[((&vk_scene.gpu.vertices).into(), 0)])?;
            cmd.bind_index_buffer((&vk_scene.gpu.indices).into(), 0, vk::IndexType::UINT32)?;
            if let Some((layout, binds)) = &fx_binds {
                cmd.bind_resources(pipeline, 2, layout, binds)?;
            }
            bound = Some((cull, None));
        }
        let material = prim
            .material
            .filter(|&m| m < default_material)
            .unwrap_or(default_material);
        if bound.and_then(|b| b.1) != Some(material) {
            match live.filter(|l| l.material == material) {
                Some(l) => {
                    let g = &vk_scene.gpu;
                    let binds = [
                        Bind::Uniform(0, &vk_scene.materials[material].0),
                        Bind::Sampled(1, l.image, l.sampler),
                        Bind::Texture(2, &g.flat_normal, &g.default_sampler),
                    ];
                    cmd.bind_resources(pipeline, 1, &pass.material_layout, &binds)?;
                }
                None => cmd.bind_descriptor_set(pipeline, 1, &vk_scene.materials[material].1),
            }
            bound = Some((cull, Some(material)));
        }
        cmd.push_constants(
            pipeline,
            vk::ShaderStageFlags::VERTEX,
            0,
            &draw_push(item.world),
        )?;
        if gp.indexed {
            cmd.draw_indexed(gp.count, 1, gp.first_index, gp.first_vertex as i32, 0);
        } else {
            cmd.draw(gp.count, 1, gp.first_vertex, 0);
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Software reference

/// Reference-rasteriser copies of a scene's textures (decoded to the values the shader
/// reads: sRGB to linear for colour textures) with mip chains where the sampler wants
/// them.
pub struct SoftScene {
    textures: HashMap<(usize, TextureUse), SoftTexture>,
    surfaces: Vec<Surface>,
    white: SoftTexture,
    flat: SoftTexture,
}

fn soft_sampler(s: &engine::scene::SamplerDesc) -> reference::Sampler {
    use engine::scene::{Filter, Wrap};
    let f = |f: Filter| match f {
        Filter::Nearest => reference::Filter::Nearest,
        Filter::Linear => reference::Filter::Linear,
    };
    let w = |w: Wrap| match w {
        Wrap::Repeat => reference::Wrap::Repeat,
        Wrap::MirroredRepeat => reference::Wrap::MirroredRepeat,
        Wrap::ClampToEdge => reference::Wrap::ClampToEdge,
    };
    reference::Sampler {
        mag: f(s.mag),
        min: f(s.min),
        mipmap: f(s.mipmap.unwrap_or(Filter::Nearest)),
        wrap_u: w(s.wrap_u),
        wrap_v: w(s.wrap_v),
    }
}

/// A texture prepared for the reference rasteriser: level 0 as stored and the decoded
/// values (with mips when `mipmapped`); see `crate::phong::twin::BoundTexture`.
pub struct SoftTexture {
    raw: reference::Texture2D,
    decoded: reference::Texture2D,
    srgb: bool,
    sampler: reference::Sampler,
    mipmapped: bool,
}

impl SoftTexture {
    /// Prepares RGBA8 texels of `usage` sampled with `sampler`.
    pub fn new(
        width: u32,
        height: u32,
        rgba8: &[u8],
        usage: TextureUse,
        sampler: &engine::scene::SamplerDesc,
    ) -> Result<SoftTexture> {
        let texels: Vec<[u8; 4]> = rgba8
            .chunks_exact(4)
            .map(|p| [p[0], p[1], p[2], p[3]])
            .collect();
        let mut raw = reference::Texture2D::from_rgba8(width, height, &texels)?;
        let srgb = usage == TextureUse::Color;
        if sampler.mipmap.is_some() {
            raw.generate_mipmaps_blit_lavapipe(srgb);
        }
        let decoded: Vec<[f32; 4]> = texels
            .iter()
            .map(|p| {
                if srgb {
                    let d = crate::srgb::fetch;
                    [d(p[0]), d(p[1]), d(p[2]), p[3] as f32 / 255.0]
                } else {
                    p.map(|b| b as f32 / 255.0)
                }
            })
            .collect();
        let mut decoded = reference::Texture2D::new(width, height, decoded)?;
        let mipmapped = sampler.mipmap.is_some();
        if mipmapped {
            decoded.generate_mipmaps();
        }
        Ok(SoftTexture {
            raw,
            decoded,
            srgb,
            sampler: soft_sampler(sampler),
            mipmapped,
        })
    }

    /// As the twin shader binds it.
    pub fn bound(&self) -> crate::phong::twin::BoundTexture<'_> {
        crate::phong::twin::BoundTexture {
            raw: &self.raw,
            decoded: &self.decoded,
            srgb: self.srgb,
            sampler: self.sampler,
            mipmapped: self.mipmapped,
        }
    }
}

impl SoftScene {
    /// Prepares `scene`'s textures for the reference rasteriser; every material has the
    /// default [`Surface`].
    pub fn new(scene: &Scene) -> Result<SoftScene> {
        Self::with_surfaces(scene, &[])
    }

    /// [`SoftScene::new`] with `surfaces[i]` as material `i`'s [`Surface`], as
    /// [`VkScene::upload_with`].
    pub fn with_surfaces(scene: &Scene, surfaces: &[Surface]) -> Result<SoftScene> {
        let mut textures = HashMap::new();
        for m in &scene.materials {
            for (t, usage) in [
                (m.base_color_texture, TextureUse::Color),
                (m.normal_texture, TextureUse::Data),
            ] {
                let Some(t) = t else { continue };
                let tex = scene
                    .textures
                    .get(t.texture)
                    .ok_or_else(|| anyhow!("texture {} does not exist", t.texture))?;
                if textures.contains_key(&(t.texture, usage)) {
                    continue;
                }
                let img = scene
                    .images
                    .get(tex.image)
                    .ok_or_else(|| anyhow!("image {} does not exist", tex.image))?;
                textures.insert(
                    (t.texture, usage),
                    SoftTexture::new(img.width, img.height, &img.rgba8, usage, &tex.sampler)?,
                );
            }
        }
        let nearest = engine::scene::SamplerDesc {
            mag: engine::scene::Filter::Nearest,
            min: engine::scene::Filter::Nearest,
            mipmap: None,
            ..engine::scene::SamplerDesc::default()
        };
        Ok(SoftScene {
            textures,
            surfaces: surfaces.to_vec(),
            white: SoftTexture::new(1, 1, &[255; 4], TextureUse::Color, &nearest)?,
            flat: SoftTexture::new(1, 1, &[128, 128, 255, 255], TextureUse::Data, &nearest)?,
        })
    }

    fn bound(
        &self,
        texture: Option<usize>,
        usage: TextureUse,
    ) -> crate::phong::twin::BoundTexture<'_> {
        match texture.and_then(|t| self.textures.get(&(t, usage))) {
            Some(t) => t.bound(),
            None if usage == TextureUse::Color => self.white.bound(),
            None => self.flat.bound(),
        }
    }
}

pub use crate::msaa::{clear_bytes, resolve_srgb, soft_target};

/// Draws `items` of `scene` into `target` with the twin shaders: the same vertices,
/// transforms, materials and frame block as [`record_scene`]; `live` replaces one
/// material's base-colour texture (render to texture).
pub fn draw_scene_soft(
    target: &mut reference::Target,
    scene: &Scene,
    soft: &SoftScene,
    frame: &FrameData,
    items: &[DrawItem],
    normal_maps: bool,
    live: Option<(usize, crate::phong::twin::BoundTexture<'_>)>,
) -> Result<()> {
    let fx = &crate::phong::fx::Fx::NONE;
    let front = reference::FrontFace::CounterClockwise;
    draw_scene_soft_fx(
        target,
        scene,
        soft,
        frame,
        items,
        normal_maps,
        live,
        fx,
        front,
    )
}

/// [`draw_scene_soft`] with effects (the twin of a [`PhongPass::with_effects`] variant:
/// `fx`'s `Some` fields are its effects) and `front` as the front-face winding.
#[allow(clippy::too_many_arguments)]
pub fn draw_scene_soft_fx(
    target: &mut reference::Target,
    scene: &Scene,
    soft: &SoftScene,
    frame: &FrameData,
    items: &[DrawItem],
    normal_maps: bool,
    live: Option<(usize, crate::phong::twin::BoundTexture<'_>)>,
    fx: &crate::phong::fx::Fx<'_>,
    front: reference::FrontFace,
) -> Result<()> {
    use reference::{ClipVertex, CompareOp, CullMode, DepthState as SoftDepth, Viewport};
    let mut pipeline = reference::Pipeline::new(Viewport::full(target.width(), target.height()));
    pipeline.samples = target.samples();
    pipeline.front_face = front;
    pipeline.depth = Some(SoftDepth {
        compare: CompareOp::Less,
        write: true,
    });
    for item in items {
        let prim = &scene.meshes[item.mesh].primitives[item.primitive];
        let material = prim.material.and_then(|m| scene.materials.get(m));
        pipeline.cull = if culls(scene, item) {
            CullMode::Back
        } else {
            CullMode::None
        };
        let push = draw_push(item.world);
        let vertices: Vec<ClipVertex<{ crate::phong::twin::VARYINGS }>> = prim
            .vertices
            .iter()
            .map(|v| {
                let floats: &[f32; 18] = bytemuck::cast_ref(v);
                let out = crate::phong::twin::vertex(frame, &push, floats);
                ClipVertex::new(out.clip, out.varyings)
            })
            .collect();
        let live_base = live.filter(|l| Some(l.0) == prim.material).map(|l| l.1);
        let shader = crate::phong::twin::PhongShader {
            frame,
            material: crate::phong::twin::MaterialBinding {
                data: material_data(
                    material,
                    Surface::of(&soft.surfaces, prim.material.filter(|_| material.is_some())),
                    normal_maps,
                ),
                base: live_base.unwrap_or_else(|| {
                    soft.bound(
                        material
                            .and_then(|m| m.base_color_texture)
                            .map(|t| t.texture),
                        TextureUse::Color,
                    )
                }),
                normal: soft.bound(
                    material
                        .and_then(|m| m.normal_texture)
                        .filter(|_| normal_maps)
                        .map(|t| t.texture),
                    TextureUse::Data,
                ),
            },
            fx: *fx,
        };
        reference::draw(
            target,
            &pipeline,
            &vertices,
            prim.indices.as_deref(),
            &shader,
        )
        .with_context(|| format!("drawing mesh {} primitive {}", item.mesh, item.primitive))?;
    }
    Ok(())
}

/// Declares a scene pass `name` drawing into the single-sample `target` (`format`,
/// `extent`) with `samples` per pixel: at 1x it renders into `target` with a transient
/// depth buffer; at 4x into transient 4x colour and depth, resolved into `target` at the
/// end of the pass by the graph. `draw` records the draws (it reads the frame `block`
/// and samples the images in `sampled`).
/// Returns `target`'s new version.
#[allow(clippy::too_many_arguments)]
pub fn add_scene_pass<'a>(
    graph: &mut Graph<'a>,
    name: &str,
    target: engine::graph::ImageHandle,
    format: vk::Format,
    extent: vk::Extent2D,
    samples: u32,
    clear: [f32; 4],
    block: BufferHandle,
    sampled: &[engine::graph::ImageHandle],
    draw: impl FnOnce(&mut RenderCommands<'_>) -> engine::Result<()> + 'a,
) -> Result<engine::graph::ImageHandle> {
    let at = ScenePassTarget::new(target, format, extent, samples);
    add_scene_pass_at(graph, name, at, clear, &[block], sampled, draw)
}

/// Where a scene pass draws (the MSAA module's target).
pub use crate::msaa::Target as ScenePassTarget;

/// [`add_scene_pass`] into one layer of an image (`at`), reading several uniform
/// `blocks` (the frame block, the effects block) in both stages. Returns the image's new
/// version.
pub fn add_scene_pass_at<'a>(
    graph: &mut Graph<'a>,
    name: &str,
    at: ScenePassTarget,
    clear: [f32; 4],
    blocks: &[BufferHandle],
    sampled: &[engine::graph::ImageHandle],
    draw: impl FnOnce(&mut RenderCommands<'_>) -> engine::Result<()> + 'a,
) -> Result<engine::graph::ImageHandle> {
    let (mut pass, out) = crate::msaa::add_pass(graph, name, &at, clear)?;
    for &block in blocks {
        read_frame_block(&mut pass, block)?;
    }
    for &image in sampled {
        pass.read(image, AccessType::Sampled(ShaderStage::Fragment))?;
    }
    pass.render(draw);
    Ok(out)
}
#[cfg(test)]
mod tests {
    use super::*;
    use engine::reflect::ShaderReflection;

    fn key(shadow_2d: bool, shadow_cube: bool, env: bool, light_map: bool) -> Effects {
        Effects {
            shadow_2d,
            shadow_cube,
            env,
            light_map,
        }
    }

    /// Set 2's bindings of a variant, as its SPIR-V declares them.
    fn fx_bindings(shader: Shader) -> Vec<u32> {
        let r = ShaderReflection::new(&shader.label(), &shader.words()).unwrap();
        r.bindings
            .iter()
            .filter(|b| b.set == 2)
            .map(|b| b.binding)
            .collect()
    }

    #[test]
    fn every_built_key_has_its_variant_and_others_are_errors_naming_the_key() {
        let mut built = 0;
        for bits in 0..16u32 {
            let e = key(bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0);
            let listed = variants::VARIANTS.contains(&e.defines().as_slice());
            match e.shader() {
                Ok(s) => {
                    assert!(listed, "{e:?}");
                    assert_eq!(s.defines, e.defines().as_slice());
                    built += 1;
                }
                Err(err) => {
                    assert!(!listed, "{e:?}: {err}");
                    let msg = err.to_string();
                    assert!(msg.contains(&format!("{e:?}")), "{msg}");
                    assert!(msg.contains(&e.defines().join(" ")), "{msg}");
                }
            }
        }
        // Every table entry is some key's (no entry with a misspelt or reordered define).
        assert_eq!(built, variants::VARIANTS.len());
        let err = key(false, false, true, true)
            .shader()
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("env: true") && err.contains("FX_ENV FX_LIGHTMAP"),
            "{err}"
        );
    }

    #[test]
    fn a_surface_reaches_the_material_block_and_defaults_off() {
        let mirror = Surface {
            reflectivity: 1.5,
            light_mapped: true,
        };
        let m = Material::default();
        let d = material_data(Some(&m), mirror, true);
        // Clamped to [0, 1], as the shader blends by it.
        assert_eq!((d.emissive[3], d.options[1]), (1.0, 1));
        let d = material_data(Some(&m), Surface::default(), true);
        assert_eq!((d.emissive[3], d.options[1]), (0.0, 0));
        // By material index; past the end and the default material (`None`) are default.
        let surfaces = [Surface::default(), mirror];
        assert_eq!(Surface::of(&surfaces, Some(1)), mirror);
        assert_eq!(Surface::of(&surfaces, Some(2)), Surface::default());
        assert_eq!(Surface::of(&surfaces, None), Surface::default());
    }

    #[test]
    fn each_variant_declares_the_set_2_bindings_of_its_effects() {
        let expected: [(Effects, &[u32]); 7] = [
            (Effects::NONE, &[]),
            (key(true, false, false, false), &[0, 1]),
            (key(false, true, false, false), &[0, 2]),
            // Reflections read no field of the block, so the optimiser drops it.
            (key(false, false, true, false), &[3]),
            (key(false, false, false, true), &[0, 4]),
            (key(true, true, false, false), &[0, 1, 2]),
            (key(true, true, true, false), &[0, 1, 2, 3]),
        ];
        for (e, bindings) in expected {
            let s = e.shader().unwrap();
            assert_eq!(fx_bindings(s), bindings, "{}", s.label());
            // The set layout the pass builds for the key has every binding the shader uses.
            let layout: Vec<u32> = e.bindings().iter().map(|b| b.0).collect();
            assert!(
                bindings.iter().all(|b| layout.contains(b)),
                "{e:?}: {layout:?}"
            );
        }
    }
}
