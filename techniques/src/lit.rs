//! A lit scene, and the techniques over it in one call each.
//!
//! [`LitScene`] is what both backends draw: a [`Scene`], the draws the camera sees, the
//! draws that cast shadows, the placed lights and the ambient term. [`VkLitScene`] is it
//! on a device (buffers, textures, materials, the shadow casters' pipelines and the
//! comparison samplers); [`SoftLitScene`] is it on the reference rasteriser. Every
//! technique then takes one of them and its parameters, and returns what the next one
//! takes:
//!
//! ```no_run
//! # fn frame<'a>(graph: &mut engine::executor::Graph<'a>, scene: &'a techniques::VkLitScene,
//! #     phong: &'a techniques::phong::PhongPass, target: techniques::msaa::Target,
//! #     view: &techniques::View) -> anyhow::Result<()> {
//! use techniques::{lit, shadow};
//! let map = shadow::add_spot_shadow(graph, scene, &shadow::ShadowParams::default())?;
//! let shadows = lit::Shadows { map_2d: Some(&map), ..Default::default() };
//! lit::add_lit_pass(graph, scene, phong, &lit::LitParams::new(target, *view), shadows)?;
//! # Ok(()) }
//! ```
//!
//! and on the reference, with the same parameters:
//!
//! ```no_run
//! # fn frame(scene: &techniques::SoftLitScene, view: &techniques::View) -> anyhow::Result<()> {
//! use techniques::{lit, shadow};
//! let map = shadow::spot_shadow_soft(scene, &shadow::ShadowParams::default())?;
//! let shadows = lit::SoftShadows { map_2d: Some(&map), ..Default::default() };
//! let target = lit::draw_lit_soft(scene, &lit::SoftLitParams::new(320, 180, 4, *view), shadows)?;
//! let rgba = techniques::msaa::resolve_srgb(&target);
//! # Ok(()) }
//! ```

use crate::msaa;
use crate::phong::fx::{DepthCube, Fx};
use crate::phong::{self, Effects, PhongInputs, PhongPass, SoftScene, Surface, VkFx, VkScene};
use crate::shadow::{self, CubeShadowMap, ShadowBlock, ShadowFilter, ShadowFormat, ShadowMap};
use crate::sky::{twin::SkyCube, SkyPass};
use crate::view::{SceneLight, View};
use anyhow::{anyhow, Result};
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::graph::ImageHandle;
use engine::scene::{DrawItem, Scene};
use engine::{vk, Context};
use reference::shadow::DepthTexture;

/// What both backends draw: the scene, its draws, its shadow casters and its lights.
#[derive(Debug, Clone)]
pub struct LitScene {
    /// The scene.
    pub scene: Scene,
    /// What the camera passes draw.
    pub drawn: Vec<DrawItem>,
    /// What the shadow passes draw (by default the same as `drawn`).
    pub casters: Vec<DrawItem>,
    /// The placed lights (at most [`phong::MAX_LIGHTS`]); shadow parameters name one by
    /// its index here.
    pub lights: Vec<SceneLight>,
    /// The ambient light, linear RGB.
    pub ambient: [f32; 3],
    /// The Phong pass's per-material surfaces (reflectivity, light-mapped), by material
    /// index; materials past its end get the default (none by default).
    pub surfaces: Vec<Surface>,
    /// Sample the materials' normal maps (default); off, every surface is flat-shaded.
    pub normal_maps: bool,
}

impl LitScene {
    /// Every draw of `scene` drawn and casting shadows, lit by `lights` and `ambient`.
    pub fn new(scene: Scene, lights: Vec<SceneLight>, ambient: [f32; 3]) -> LitScene {
        let drawn = scene.draw_items();
        LitScene {
            casters: drawn.clone(),
            drawn,
            scene,
            lights,
            ambient,
            surfaces: Vec::new(),
            normal_maps: true,
        }
    }

    /// The placed light `index`, or an error naming it and how many there are.
    pub fn light(&self, index: usize) -> Result<&SceneLight> {
        self.lights
            .get(index)
            .ok_or_else(|| anyhow!("light {index}: the scene has {} lights", self.lights.len()))
    }
}

/// A [`LitScene`] on a device: its buffers, textures and materials ([`VkScene`]), the
/// depth-only pipelines of its shadow passes (one per [`ShadowFormat`]) and the
/// comparison samplers the lit pass reads shadow maps with.
pub struct VkLitScene {
    /// The scene it draws.
    pub lit: LitScene,
    /// Its vertices, indices, textures and materials on the device.
    pub gpu: VkScene,
    casters: [shadow::ShadowPipeline; 2],
    compare_nearest: Sampler,
    compare_linear: Sampler,
    env_sampler: Sampler,
}

impl VkLitScene {
    /// Uploads `lit` and builds the shadow pipelines and samplers.
    pub fn new(ctx: &Context, lit: LitScene) -> Result<VkLitScene> {
        Ok(VkLitScene {
            gpu: VkScene::upload_with(ctx, &lit.scene, lit.normal_maps, &lit.surfaces)?,
            env_sampler: crate::cube_capture::env_sampler(ctx)?,
            casters: [
                shadow::ShadowPipeline::for_format(ctx, ShadowFormat::D16)?,
                shadow::ShadowPipeline::for_format(ctx, ShadowFormat::D32)?,
            ],
            compare_nearest: shadow::shadow_sampler(ctx, "shadow compare nearest", false)?,
            compare_linear: shadow::shadow_sampler(ctx, "shadow compare linear", true)?,
            lit,
        })
    }

    /// The depth-only pipeline for `format` maps.
    pub fn caster(&self, format: ShadowFormat) -> &shadow::ShadowPipeline {
        &self.casters[format as usize]
    }

    /// The comparison sampler with `filter`.
    pub fn compare_sampler(&self, filter: ShadowFilter) -> &Sampler {
        match filter {
            ShadowFilter::Nearest => &self.compare_nearest,
            ShadowFilter::Linear => &self.compare_linear,
        }
    }
}

/// A [`LitScene`] on the reference rasteriser: its textures decoded as the sampler reads
/// them.
pub struct SoftLitScene {
    /// The scene it draws.
    pub lit: LitScene,
    /// Its textures.
    pub textures: SoftScene,
}

impl SoftLitScene {
    /// Decodes `lit`'s textures.
    pub fn new(lit: LitScene) -> Result<SoftLitScene> {
        Ok(SoftLitScene {
            textures: SoftScene::with_surfaces(&lit.scene, &lit.surfaces)?,
            lit,
        })
    }
}

/// The shadow maps a lit pass reads on Vulkan (each from this frame's graph).
#[derive(Debug, Clone, Copy, Default)]
pub struct Shadows<'m> {
    /// A spot or directional light's 2D map ([`shadow::add_spot_shadow`], ...).
    pub map_2d: Option<&'m ShadowMap>,
    /// A point light's cube map ([`shadow::add_point_shadow`]).
    pub cube: Option<&'m CubeShadowMap>,
}

impl<'m> Shadows<'m> {
    /// A spot or directional light's 2D map, and no cube.
    pub fn with_map(map: &'m ShadowMap) -> Self {
        Shadows {
            map_2d: Some(map),
            cube: None,
        }
    }
}

/// The shadow maps a lit pass reads on the reference.
#[derive(Debug, Clone, Copy, Default)]
pub struct SoftShadows<'m> {
    /// A spot or directional light's 2D map ([`shadow::spot_shadow_soft`], ...).
    pub map_2d: Option<&'m ShadowMap<DepthTexture>>,
    /// A point light's cube map ([`shadow::point_shadow_soft`]).
    pub cube: Option<&'m CubeShadowMap<DepthCube>>,
}

/// The effects block for these maps, and the effects they need the Phong variant to have.
fn block_of<A, B>(map_2d: Option<&ShadowMap<A>>, cube: Option<&CubeShadowMap<B>>) -> ShadowBlock {
    ShadowBlock {
        map_2d: map_2d.map(|m| (m.light, m.clip_from_world, m.size, m.pcf_radius)),
        cube: cube.map(|c| (c.light, c.near, c.far)),
    }
}

fn effects_of(shadow_2d: bool, shadow_cube: bool, env: bool) -> Effects {
    Effects {
        shadow_2d,
        shadow_cube,
        env,
        light_map: false,
    }
}

/// How a lit pass draws on Vulkan.
#[derive(Clone)]
pub struct LitParams<'s> {
    /// Where it draws, with how many samples (resolved at the end of the pass).
    pub target: msaa::Target,
    /// The camera.
    pub view: View,
    /// The clear colour, linear RGBA.
    pub clear: [f32; 4],
    /// The pass's name in the graph (and in validation messages).
    pub name: &'static str,
    /// Draw the sky box behind the scene first, in the same pass.
    pub sky: Option<&'s SkyPass>,
    /// Reflect this environment cube map (from [`crate::cube_capture::add_environment`]
    /// this frame) on reflective surfaces.
    pub env: Option<ImageHandle>,
    /// Draw these instead of the scene's `drawn`.
    pub drawn: Option<&'s [DrawItem]>,
    /// This frame's lights instead of the scene's (lights that move); shadow maps still
    /// name their light in the scene's list.
    pub lights: Option<Vec<SceneLight>>,
}

impl<'a> LitParams<'a> {
    /// The sky box drawn first, behind everything.
    pub fn with_sky(self, sky: &'a SkyPass) -> Self {
        LitParams {
            sky: Some(sky),
            ..self
        }
    }

    /// `target` seen by `view`, cleared to black, named "lit", no sky.
    pub fn new(target: msaa::Target, view: View) -> Self {
        LitParams {
            target,
            view,
            clear: [0.0; 4],
            name: "lit",
            sky: None,
            env: None,
            drawn: None,
            lights: None,
        }
    }
}

/// How a lit pass draws on the reference.
#[derive(Debug, Clone)]
pub struct SoftLitParams<'s> {
    /// Target width.
    pub width: u32,
    /// Target height.
    pub height: u32,
    /// Samples per pixel (1 or 4).
    pub samples: u32,
    /// The depth buffer's format (as [`msaa::Target::depth_format`]; default
    /// [`msaa::DEFAULT_DEPTH_FORMAT`]).
    pub depth_format: vk::Format,
    /// The camera.
    pub view: View,
    /// The clear colour, linear RGBA.
    pub clear: [f32; 4],
    /// Which winding faces the camera (mirrored views wind clockwise).
    pub front: reference::FrontFace,
    /// Draw the sky behind the scene first.
    pub sky: Option<&'s SkyCube>,
    /// Reflect this environment cube map on reflective surfaces.
    pub env: Option<&'s SkyCube>,
    /// Draw these instead of the scene's `drawn`.
    pub drawn: Option<&'s [DrawItem]>,
    /// This frame's lights instead of the scene's, as [`LitParams::lights`].
    pub lights: Option<Vec<SceneLight>>,
}

impl SoftLitParams<'_> {
    /// A `width` x `height` target with `samples` per pixel seen by `view`, cleared to
    /// black, counter-clockwise front faces, no sky.
    pub fn new(width: u32, height: u32, samples: u32, view: View) -> Self {
        SoftLitParams {
            width,
            height,
            samples,
            depth_format: msaa::DEFAULT_DEPTH_FORMAT,
            view,
            clear: [0.0; 4],
            front: reference::FrontFace::CounterClockwise,
            sky: None,
            env: None,
            drawn: None,
            lights: None,
        }
    }
}

/// Declares the lit pass: the frame and effects blocks (two small upload passes), then
/// one pass drawing `scene`'s draws with `phong` (and the sky first, when asked) into
/// `params.target`, reading `shadows`. `phong` must have been built with exactly the
/// effects `shadows` provides and for the target's format and sample count; otherwise
/// the error names the pass and what differs. Returns the target's new version.
pub fn add_lit_pass<'a>(
    graph: &mut Graph<'a>,
    scene: &'a VkLitScene,
    phong: &'a PhongPass,
    params: &LitParams<'a>,
    shadows: Shadows<'_>,
) -> Result<ImageHandle> {
    let name = params.name;
    let lit = &scene.lit;
    let want = effects_of(
        shadows.map_2d.is_some(),
        shadows.cube.is_some(),
        params.env.is_some(),
    );
    if phong.effects() != want {
        return Err(anyhow!(
            "lit pass `{name}`: the Phong pass has effects {:?}, the frame gives {want:?}",
            phong.effects()
        ));
    }
    let depth = params.target.depth_format;
    if phong.depth_format() != depth || params.sky.is_some_and(|s| s.depth_format() != depth) {
        return Err(anyhow!(
            "lit pass `{name}`: its depth buffer is {depth:?}, the Phong pass is built for \
             {:?}{}",
            phong.depth_format(),
            params.sky.map_or(String::new(), |s| format!(
                " and the sky for {:?}",
                s.depth_format()
            ))
        ));
    }
    let lights = params.lights.as_deref().unwrap_or(&lit.lights);
    let frame = phong::frame_data(&params.view, lit.ambient, lights)?;
    let frame = phong::add_frame_block_pass(graph, &format!("{name} frame block"), frame)?;
    let fx_block = if want == Effects::NONE {
        None
    } else {
        let data = block_of(shadows.map_2d, shadows.cube).fx_data();
        Some(phong::add_block_pass(
            graph,
            &format!("{name} effects block"),
            data,
        )?)
    };
    let map_2d = shadows
        .map_2d
        .map(|m| (m.map, scene.compare_sampler(m.filter)));
    let cube = shadows
        .cube
        .map(|c| (c.map, scene.compare_sampler(ShadowFilter::Nearest)));
    let env = params.env.map(|e| (e, &scene.env_sampler));
    let drawn = params.drawn.unwrap_or(&lit.drawn);
    let at = params.target;
    let sky = params.sky.map(|s| {
        (
            s,
            crate::sky::sky_push(&params.view, at.extent.width, at.extent.height),
        )
    });
    let inputs = PhongInputs {
        fx: fx_block.map(|block| VkFx {
            block,
            shadow_map: map_2d,
            shadow_cube: cube,
            env,
            light_map: None,
        }),
        ..PhongInputs::new(frame)
    };
    phong::add_scene_pass_at(
        graph,
        name,
        at,
        params.clear,
        |pass| phong.declare(pass, &inputs),
        move |cmd, reads| {
            if let Some((sky, push)) = &sky {
                sky.record(cmd, at.samples, push)?;
            }
            phong::record_scene(
                cmd, phong, &scene.gpu, &lit.scene, &reads, drawn, at.samples,
            )
        },
    )
}

/// The twin of [`add_lit_pass`]: the same draws, blocks and shadow lookups on the
/// reference rasteriser. Returns the (multisampled) target; resolve it with
/// [`msaa::resolve_srgb`].
pub fn draw_lit_soft(
    scene: &SoftLitScene,
    params: &SoftLitParams<'_>,
    shadows: SoftShadows<'_>,
) -> Result<reference::Target> {
    let lit = &scene.lit;
    let lights = params.lights.as_deref().unwrap_or(&lit.lights);
    let frame = phong::frame_data(&params.view, lit.ambient, lights)?;
    let fx = Fx {
        data: block_of(shadows.map_2d, shadows.cube).fx_data(),
        shadow_map: shadows
            .map_2d
            .map(|m| (&m.map, shadow::soft_compare_sampler(m.filter))),
        shadow_cube: shadows.cube.map(|c| &c.map),
        env: params.env,
        ..Fx::NONE
    };
    let (w, h, depth) = (params.width, params.height, params.depth_format);
    let mut target = msaa::soft_target_with(w, h, params.samples, depth, params.clear)?;
    if let Some(cube) = params.sky {
        let push = crate::sky::sky_push(&params.view, params.width, params.height);
        crate::sky::draw_sky_soft(&mut target, push, cube)?;
    }
    phong::draw_scene_soft_fx(
        &mut target,
        &lit.scene,
        &scene.textures,
        &frame,
        params.drawn.unwrap_or(&lit.drawn),
        lit.normal_maps,
        None,
        &fx,
        params.front,
    )?;
    Ok(target)
}

/// The reference's front-face winding for a Vulkan pipeline's `front`.
pub fn soft_front_face(front: vk::FrontFace) -> reference::FrontFace {
    if front == vk::FrontFace::CLOCKWISE {
        reference::FrontFace::Clockwise
    } else {
        reference::FrontFace::CounterClockwise
    }
}
