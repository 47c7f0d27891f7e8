//! The Blinn-Phong scene pass with its effects, on both backends:
//!
//! - [`frame_data`] turns a [`View`] and placed lights into the frame block
//!   ([`FrameData`]) that both backends read, computed once on the CPU;
//! - [`PhongPass`] + [`VkScene`] record the pass on Vulkan (`techniques/shaders/phong*`):
//!   one pipeline per (sample count, culling), its layout reflected from the SPIR-V, so a
//!   binding is written once, in the GLSL. [`Effects`] is the pipeline key that picks the
//!   variant of `phong.frag` (shadow maps, environment reflections, light maps) among
//!   those [`variants`] lists. Materials are static sets ([`StaticSet`]) made for set 1
//!   of [`material_shaders`]; the frame block, the effects' resources ([`VkFx`]) and a
//!   live texture are declared on the graph pass by [`PhongPass::declare`], as the
//!   variant's reflection says, and its tokens are all [`record_scene`] can bind:
//!
//!   ```no_run
//!   # use techniques::phong::{self, PhongInputs, PhongPass, VkScene, ScenePassTarget};
//!   # fn f<'a>(graph: &mut engine::executor::Graph<'a>, phong: &'a PhongPass,
//!   #     gpu: &'a VkScene, scene: &'a engine::scene::Scene, at: ScenePassTarget,
//!   #     block: engine::graph::BufferHandle, items: &'a [engine::scene::DrawItem])
//!   #     -> anyhow::Result<()> {
//!   phong::add_scene_pass_at(
//!       graph,
//!       "phong",
//!       at,
//!       [0.0; 4],
//!       |pass| phong.declare(pass, &PhongInputs::new(block)),
//!       move |cmd, reads| phong::record_scene(cmd, phong, gpu, scene, &reads, items, 1),
//!   )?;
//!   # Ok(()) }
//!   ```
//! - [`SoftScene`] draws the same draws on the reference rasteriser with the Rust twins
//!   ([`twin`], [`fx`]); [`uniforms`] holds the blocks both read.

use crate::shaders::{self, Shader};
use anyhow::{anyhow, Context as _, Result};
use engine::binding::{SampledImage, ShaderBind, UniformBuffer};
use engine::commands::RenderCommands;
use engine::descriptors::{Sampler, StaticSet};
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3};
use engine::graph::{AccessType, BufferHandle, ImageHandle, ShaderStage};
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::reflect::ReflectedLayout;
use engine::renderer::Pass;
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

/// Pipelines of the Phong pass for one [`Effects`] key. Their layouts are reflected from
/// `phong.vert` and the key's variant of `phong.frag`: the GLSL is the one place a binding
/// is written. [`PhongPass::declare`] declares what the variant reads on a graph pass
/// and returns the only tokens [`record_scene`] can bind.
pub struct PhongPass {
    layout: ReflectedLayout,
    effects: Effects,
    depth_format: vk::Format,
    pipelines: HashMap<(u32, bool), Pipeline>,
}

/// The shaders the static material sets (set 1) are made for: `phong.vert` and the plain
/// `phong.frag`, reflected. Every variant declares set 1 alike ([`PhongPass::with_formats`]
/// checks it), so one [`VkScene`] serves every [`PhongPass`].
pub fn material_shaders() -> Result<ReflectedLayout> {
    let (vs, fs) = (shaders::PHONG_VERT, shaders::PHONG_FRAG);
    Ok(ReflectedLayout::from_spirv(&[
        (vs.name, &vs.words()),
        (&fs.label(), &fs.words()),
    ])?)
}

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

    /// One 2D shadow map (`FX_SHADOW_2D`): a spot or directional light's.
    pub const SHADOW_2D: Effects = Effects {
        shadow_2d: true,
        ..Effects::NONE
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
}

/// The effects' resources for one frame, as graph handles before the pass declares them:
/// [`PhongPass::declare`] declares exactly those the variant's shader reads, and refuses
/// one it needs but is not given, or one it does not read.
#[derive(Clone, Copy)]
pub struct VkFx<'a> {
    /// The `Effects` block ([`add_block_pass`] with a [`crate::phong::fx::FxData`]).
    pub block: BufferHandle,
    /// The 2D shadow map and its comparison sampler.
    pub shadow_map: Option<(ImageHandle, &'a Sampler)>,
    /// The cube shadow map and its comparison sampler.
    pub shadow_cube: Option<(ImageHandle, &'a Sampler)>,
    /// The environment cube map.
    pub env: Option<(ImageHandle, &'a Sampler)>,
    /// The light-map atlas (a static texture).
    pub light_map: Option<(&'a engine::resources::Image, &'a Sampler)>,
}

/// What a Phong draw reads this frame: the frame block, the effects' resources (for a
/// pass with effects) and a live texture.
#[derive(Clone, Copy)]
pub struct PhongInputs<'a> {
    /// The frame block ([`add_frame_block_pass`]).
    pub frame: BufferHandle,
    /// The effects' resources; `None` for a pass without effects.
    pub fx: Option<VkFx<'a>>,
    /// A material whose base colour is an image rendered this frame.
    pub live: Option<LiveTexture<'a>>,
}

impl<'a> PhongInputs<'a> {
    /// Only the frame block.
    pub fn new(frame: BufferHandle) -> Self {
        Self {
            frame,
            fx: None,
            live: None,
        }
    }
}

/// What [`PhongPass::declare`] declared on a pass: the tokens [`record_scene`] binds, so a
/// read cannot be bound without being declared, nor declared without being bound.
#[derive(Clone, Copy)]
pub struct PhongReads<'a> {
    frame: UniformBuffer,
    fx: Option<FxReads<'a>>,
    live: Option<(usize, SampledImage, &'a Sampler)>,
}

#[derive(Clone, Copy)]
struct FxReads<'a> {
    block: Option<UniformBuffer>,
    shadow_map: Option<(SampledImage, &'a Sampler)>,
    shadow_cube: Option<(SampledImage, &'a Sampler)>,
    env: Option<(SampledImage, &'a Sampler)>,
    light_map: Option<(&'a engine::resources::Image, &'a Sampler)>,
}

impl FxReads<'_> {
    fn binds(&self) -> Vec<ShaderBind<'_>> {
        let mut b = Vec::new();
        b.extend(self.block.map(|t| ShaderBind::UniformBuffer(0, t)));
        b.extend(self.shadow_map.map(|(t, s)| ShaderBind::Sampled(1, t, s)));
        b.extend(self.shadow_cube.map(|(t, s)| ShaderBind::Sampled(2, t, s)));
        b.extend(self.env.map(|(t, s)| ShaderBind::Sampled(3, t, s)));
        b.extend(self.light_map.map(|(i, s)| ShaderBind::Texture(4, i, s)));
        b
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

    /// What its shaders declare (`phong.vert` and the variant), merged.
    pub fn layout(&self) -> &ReflectedLayout {
        &self.layout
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
        let vs = shaders::PHONG_VERT.words();
        let fs_shader = effects.shader()?;
        let fs = fs_shader.words();
        let layout =
            ReflectedLayout::from_spirv(&[("phong.vert", &vs), (&fs_shader.label(), &fs)])?;
        // The scene's static material sets are made for the plain variant's set 1.
        let materials = material_shaders()?;
        let (mine, theirs) = (layout.set(1), materials.set(1));
        if !matches!((mine, theirs), (Some(a), Some(b)) if a.same_layout(b)) {
            return Err(anyhow!(
                "{} declares set 1 unlike the material sets VkScene makes (for {})",
                layout.shader_names(),
                materials.shader_names()
            ));
        }
        let mut pipelines = HashMap::new();
        for &samples in sample_counts {
            for cull in [false, true] {
                let name = format!(
                    "{} {samples}x{}",
                    fs_shader.label(),
                    if cull { " cull" } else { "" }
                );
                let mut d = GraphicsPipelineDesc::reflected(&name, &vs, Some(&fs), color_format);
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
                pipelines.insert((samples, cull), Pipeline::graphics(ctx, &d)?);
            }
        }
        Ok(PhongPass {
            layout,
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

    /// The stages that use set `set` binding `binding`, if the variant's shaders do.
    fn used(&self, set: u32, binding: u32) -> Option<vk::ShaderStageFlags> {
        self.layout
            .set(set)
            .and_then(|s| s.binding(binding))
            .map(|b| b.stages)
    }

    /// Declares on `pass` what this variant's shaders read of `inputs`, as its reflection
    /// says: the frame block in every stage that uses it, and each effect's resource only
    /// where the variant has its binding (the environment-only variant reads no effects
    /// block, so none is declared). A resource the variant reads but `inputs` lacks, or
    /// one it does not read but `inputs` gives, is an error naming the pass, the variant
    /// and the binding.
    pub fn declare<'a>(
        &self,
        pass: &mut Pass<'_, '_>,
        inputs: &PhongInputs<'a>,
    ) -> Result<PhongReads<'a>> {
        let variant = self.effects.shader().map_or("?".into(), |s| s.label());
        let pass_name = pass.name();
        let frame_stages = self
            .used(0, 0)
            .ok_or_else(|| anyhow!("{}: no frame block", self.layout.shader_names()))?;
        let frame = pass.uniform_in(inputs.frame, frame_stages)?;
        let fx = match (self.effects != Effects::NONE, inputs.fx) {
            (false, None) => None,
            (false, Some(_)) => {
                return Err(anyhow!(
                    "pass `{pass_name}`: the Phong variant {variant} has no effects, but effects were given"
                ))
            }
            (true, None) => {
                return Err(anyhow!(
                    "pass `{pass_name}`: the Phong variant {variant} needs its effects' resources"
                ))
            }
            (true, Some(fx)) => {
                let mismatch = |binding: u32, what: &str, used: bool| {
                    let name = self.layout.set(2).and_then(|s| s.binding(binding));
                    let name = name.map_or(String::new(), |b| format!(" (`{}`)", b.name));
                    if used {
                        anyhow!("pass `{pass_name}`: the Phong variant {variant} reads set 2 binding {binding}{name}, {what}, which the frame does not give")
                    } else {
                        anyhow!("pass `{pass_name}`: the frame gives {what} for set 2 binding {binding}, which the Phong variant {variant} does not read")
                    }
                };
                let mut sampled = |binding: u32, what: &str, given: Option<(ImageHandle, &'a Sampler)>| -> Result<Option<(SampledImage, &'a Sampler)>> {
                    match (self.used(2, binding), given) {
                        (None, None) => Ok(None),
                        (None, Some(_)) => Err(mismatch(binding, what, false)),
                        (Some(_), None) => Err(mismatch(binding, what, true)),
                        (Some(stages), Some((image, sampler))) => {
                            let stage = fragment_only(stages, &pass_name, &variant, binding)?;
                            Ok(Some((pass.sampled(image, stage)?, sampler)))
                        }
                    }
                };
                let shadow_map = sampled(1, "a 2D shadow map", fx.shadow_map)?;
                let shadow_cube = sampled(2, "a cube shadow map", fx.shadow_cube)?;
                let env = sampled(3, "an environment map", fx.env)?;
                let light_map = match (self.used(2, 4).is_some(), fx.light_map) {
                    (true, None) => return Err(mismatch(4, "a light map", true)),
                    (false, Some(_)) => return Err(mismatch(4, "a light map", false)),
                    (_, given) => given,
                };
                let block = self
                    .used(2, 0)
                    .map(|stages| pass.uniform_in(fx.block, stages))
                    .transpose()?;
                Some(FxReads {
                    block,
                    shadow_map,
                    shadow_cube,
                    env,
                    light_map,
                })
            }
        };
        let live = match inputs.live {
            None => None,
            Some(l) => {
                let stages = self.used(1, 1).unwrap_or(vk::ShaderStageFlags::FRAGMENT);
                let stage = fragment_only(stages, &pass_name, &variant, 1)?;
                Some((l.material, pass.sampled(l.image, stage)?, l.sampler))
            }
        };
        Ok(PhongReads { frame, fx, live })
    }
}

/// The graph tracks a sampled read per stage; the Phong shaders sample in the fragment
/// stage only, and a change that samples elsewhere must say so here.
fn fragment_only(
    stages: vk::ShaderStageFlags,
    pass: &str,
    variant: &str,
    binding: u32,
) -> Result<ShaderStage> {
    if stages == vk::ShaderStageFlags::FRAGMENT {
        Ok(ShaderStage::Fragment)
    } else {
        Err(anyhow!(
            "pass `{pass}`: the Phong variant {variant} samples binding {binding} in {stages:?}; the pass declares fragment reads only"
        ))
    }
}

/// A scene on the device: geometry, textures and one static descriptor set per material
/// (plus one for the default material), made for [`material_shaders`]' set 1.
pub struct VkScene {
    /// Buffers and textures.
    pub gpu: GpuScene,
    materials: Vec<(Buffer, StaticSet)>,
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
        let shaders = material_shaders()?;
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
            let set = StaticSet::new(
                ctx,
                &format!("material {i}"),
                &shaders,
                1,
                &[
                    ShaderBind::Uniform(0, &ubo),
                    ShaderBind::Texture(1, base.0, base.1),
                    ShaderBind::Texture(2, normal.0, normal.1),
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

/// A material whose base-colour texture is an image rendered earlier in the same frame
/// (render to texture): the pass that draws with it declares `image` sampled, and the
/// material's set is built per frame with the graph's view and layout.
#[derive(Clone, Copy)]
pub struct LiveTexture<'a> {
    /// The material (index into `Scene::materials`).
    pub material: usize,
    /// The graph image, as the reading pass declared it.
    pub image: ImageHandle,
    /// How to sample it.
    pub sampler: &'a engine::descriptors::Sampler,
}

/// Records every draw of `items` with the Phong pipelines for `samples`, binding what
/// [`PhongPass::declare`] declared (`reads`): the frame block (set 0), each material's
/// static set or the live texture's per-frame set (set 1), the effects (set 2).
#[allow(clippy::too_many_arguments)]
pub fn record_scene(
    cmd: &mut RenderCommands<'_>,
    pass: &PhongPass,
    vk_scene: &VkScene,
    scene: &Scene,
    reads: &PhongReads<'_>,
    items: &[DrawItem],
    samples: u32,
) -> engine::Result<()> {
    let invalid = |e: anyhow::Error| engine::EngineError::InvalidArgument(e.to_string());
    let default_material = vk_scene.materials.len() - 1;
    let bind_pipeline = |cmd: &mut RenderCommands<'_>, cull: bool| -> engine::Result<&Pipeline> {
        let pipeline = pass.pipeline(samples, cull).map_err(invalid)?;
        cmd.bind_graphics_pipeline(pipeline);
        cmd.bind_set(pipeline, 0, &[ShaderBind::UniformBuffer(0, reads.frame)])?;
        cmd.bind_vertex_buffers(0, &[((&vk_scene.gpu.vertices).into(), 0)])?;
        cmd.bind_index_buffer((&vk_scene.gpu.indices).into(), 0, vk::IndexType::UINT32)?;
        if let Some(fx) = &reads.fx {
            cmd.bind_set(pipeline, 2, &fx.binds())?;
        }
        Ok(pipeline)
    };
    let bind_live = |cmd: &mut RenderCommands<'_>, pipeline: &Pipeline| -> engine::Result<()> {
        let Some((material, image, sampler)) = reads.live else {
            return Ok(());
        };
        let g = &vk_scene.gpu;
        let binds = [
            ShaderBind::Uniform(0, &vk_scene.materials[material].0),
            ShaderBind::Sampled(1, image, sampler),
            ShaderBind::Texture(2, &g.flat_normal, &g.default_sampler),
        ];
        cmd.bind_set(pipeline, 1, &binds)
    };
    let material_of = |item: &DrawItem| {
        let prim = &scene.meshes[item.mesh].primitives[item.primitive];
        prim.material
            .filter(|&m| m < default_material)
            .unwrap_or(default_material)
    };
    let live_drawn = reads
        .live
        .is_some_and(|(m, ..)| items.iter().any(|i| material_of(i) == m));
    if items.is_empty() || (reads.live.is_some() && !live_drawn) {
        // Nothing draws with some declared read; bind the sets anyway, so what the pass
        // declared is what it bound (the end-of-pass check) and the frame goes on.
        let pipeline = bind_pipeline(cmd, false)?;
        bind_live(cmd, pipeline)?;
    }
    let mut bound: Option<(bool, Option<usize>)> = None;
    for item in items {
        let gp = vk_scene.gpu.primitives[item.mesh][item.primitive];
        let cull = culls(scene, item);
        let pipeline = pass.pipeline(samples, cull).map_err(invalid)?;
        if bound.map(|b| b.0) != Some(cull) {
            bind_pipeline(cmd, cull)?;
            bound = Some((cull, None));
        }
        let material = material_of(item);
        if bound.and_then(|b| b.1) != Some(material) {
            match reads.live.filter(|l| l.0 == material) {
                Some(_) => bind_live(cmd, pipeline)?,
                None => cmd.bind_static_set(pipeline, 1, &vk_scene.materials[material].1)?,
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
/// end of the pass by the graph. `declare` declares what the draws read (usually
/// [`PhongPass::declare`]) and its tokens go to `draw`, which records the draws.
/// Returns `target`'s new version.
#[allow(clippy::too_many_arguments)]
pub fn add_scene_pass<'a, R: 'a>(
    graph: &mut Graph<'a>,
    name: &str,
    target: ImageHandle,
    format: vk::Format,
    extent: vk::Extent2D,
    samples: u32,
    clear: [f32; 4],
    declare: impl FnOnce(&mut Pass<'_, 'a>) -> Result<R>,
    draw: impl FnOnce(&mut RenderCommands<'_>, R) -> engine::Result<()> + 'a,
) -> Result<ImageHandle> {
    let at = ScenePassTarget::new(target, format, extent, samples);
    add_scene_pass_at(graph, name, at, clear, declare, draw)
}

/// Where a scene pass draws (the MSAA module's target).
pub use crate::msaa::Target as ScenePassTarget;

/// [`add_scene_pass`] into one layer of an image, or with another depth format (`at`).
/// Returns the image's new version.
pub fn add_scene_pass_at<'a, R: 'a>(
    graph: &mut Graph<'a>,
    name: &str,
    at: ScenePassTarget,
    clear: [f32; 4],
    declare: impl FnOnce(&mut Pass<'_, 'a>) -> Result<R>,
    draw: impl FnOnce(&mut RenderCommands<'_>, R) -> engine::Result<()> + 'a,
) -> Result<ImageHandle> {
    let (mut pass, out) = crate::msaa::add_pass(graph, name, &at, clear)?;
    let reads = declare(&mut pass)?;
    pass.render(move |cmd| draw(cmd, reads));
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

    /// `phong.vert` and the variant `fs`, reflected and merged.
    fn phong_vert_and(fs: Shader) -> ReflectedLayout {
        let vs = shaders::PHONG_VERT;
        ReflectedLayout::from_spirv(&[(vs.name, &vs.words()), (&fs.label(), &fs.words())]).unwrap()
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
        let materials = material_shaders().unwrap();
        let material_set = materials.set(1).unwrap();
        // Set 1 as the static material sets are made: uniform, base colour, normal map.
        let b: Vec<_> = material_set
            .bindings
            .iter()
            .map(|b| (b.binding, b.ty))
            .collect();
        let sampler = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        assert_eq!(
            b,
            [
                (0, vk::DescriptorType::UNIFORM_BUFFER),
                (1, sampler),
                (2, sampler)
            ]
        );
        for (e, bindings) in expected {
            let s = e.shader().unwrap();
            assert_eq!(fx_bindings(s), bindings, "{}", s.label());
            // Every variant declares set 1 as the material sets are made, so one VkScene
            // binds with each.
            let v = phong_vert_and(s);
            assert!(v.set(1).unwrap().same_layout(material_set), "{}", s.label());
        }
    }
}
