//! A lit sample in one description: its scene, the shadow maps it renders first, the
//! camera, and the name and clear of its lit pass. [`run`] draws it on either backend
//! with the techniques' one-call halves (`techniques::shadow::add_*_shadow` and
//! `techniques::lit::add_lit_pass` on Vulkan, their `*_soft` twins on the reference), so
//! a sample that is "this scene, these shadows, this camera" writes no frame code at all.

use crate::frames::FrameArgs;
use crate::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use crate::window::WindowArgs;
use crate::CommonArgs;
use anyhow::Result;
use engine::executor::Graph;
use engine::graph::ImageHandle;
use engine::scene::DrawItem;
use engine::{vk, Context};
use std::process::ExitCode;
use techniques::cube_capture::{self, CubeCapture};
use techniques::lit::{self, LitParams, Shadows, SoftLitParams, SoftShadows};
use techniques::phong::{Effects, PhongPass};
use techniques::shadow::{self, CubeShadowParams, ShadowParams};
use techniques::sky::{twin::SkyCube, SkyPass};
use techniques::{msaa, LitScene, SoftLitScene, View, VkLitScene};

/// What a lit sample draws each frame.
pub struct LitSample<'s> {
    /// The scene, its draws, casters and lights.
    pub scene: LitScene,
    /// A 2D shadow map of a spot or directional light, rendered first (the software
    /// backend times it as the pass "shadow map").
    pub shadow_2d: Option<ShadowParams>,
    /// A point light's cube shadow map, rendered first ("cube shadow").
    pub shadow_cube: Option<CubeShadowParams>,
    /// The lit pass's name (in the graph and in the software backend's timings).
    pub pass: &'static str,
    /// Its clear colour, linear RGBA.
    pub clear: [f32; 4],
    /// The winding of its front faces (clockwise for mirrored views).
    pub front: vk::FrontFace,
    /// The camera for a target of this size at this frame.
    pub view: &'s dyn Fn(vk::Extent2D, FrameTime) -> View,
    /// A sky box drawn first in the lit pass: its faces' size and its six sRGB faces
    /// (`techniques::sky::sky_faces`, ...).
    pub sky: Option<(u32, &'s [Vec<u8>; 6])>,
    /// The lights of each frame, for lights that move (`None`: the scene's).
    pub lights: Option<&'s dyn Fn(FrameTime) -> Vec<techniques::SceneLight>>,
    /// An environment cube map captured first, drawing these draws (no effects), and
    /// reflected by the lit pass's reflective surfaces. On Vulkan it is captured in the
    /// target's format.
    pub environment: Option<(CubeCapture, &'s [DrawItem])>,
}

impl<'s> LitSample<'s> {
    /// `scene` seen by `view`, lit in the pass `pass` cleared to `clear`: counter-clockwise
    /// front faces, the scene's lights, and no shadow, sky or environment (set those
    /// fields to add them).
    pub fn new(
        scene: LitScene,
        pass: &'static str,
        clear: [f32; 4],
        view: &'s dyn Fn(vk::Extent2D, FrameTime) -> View,
    ) -> Self {
        LitSample {
            scene,
            shadow_2d: None,
            shadow_cube: None,
            pass,
            clear,
            front: vk::FrontFace::COUNTER_CLOCKWISE,
            view,
            sky: None,
            lights: None,
            environment: None,
        }
    }

    fn effects(&self) -> Effects {
        Effects {
            shadow_2d: self.shadow_2d.is_some(),
            shadow_cube: self.shadow_cube.is_some(),
            env: self.environment.is_some(),
            light_map: false,
        }
    }
}

/// Runs `sample` per the command-line contract ([`scene_app::run`]).
pub fn run(
    name: &str,
    common: &CommonArgs,
    frames: &FrameArgs,
    window: &WindowArgs,
    args: &SceneArgs,
    sample: &LitSample<'_>,
) -> ExitCode {
    let msaa = args.msaa;
    scene_app::run(
        name,
        common,
        frames,
        window,
        args,
        |ctx: &Context, format| {
            let effects = sample.effects();
            let sky = match sample.sky {
                Some((size, faces)) => Some(SkyPass::new(ctx, format, &[msaa], size, faces)?),
                None => None,
            };
            let capture = match sample.environment {
                Some(_) => Some(cube_capture::phong_pass(ctx, format, Effects::NONE)?),
                None => None,
            };
            Ok(Vulkan {
                sample,
                sky,
                capture,
                scene: VkLitScene::new(ctx, sample.scene.clone())?,
                phong: PhongPass::with_effects(ctx, format, &[msaa], effects, sample.front)?,
                format,
                msaa,
            })
        },
        || {
            Ok(Soft {
                sample,
                sky: sample.sky.map(|(size, faces)| SkyCube {
                    size,
                    faces: faces.clone(),
                }),
                scene: SoftLitScene::new(sample.scene.clone())?,
                msaa,
            })
        },
    )
}

struct Vulkan<'s> {
    sample: &'s LitSample<'s>,
    sky: Option<SkyPass>,
    /// The environment capture's Phong pipelines.
    capture: Option<PhongPass>,
    scene: VkLitScene,
    phong: PhongPass,
    format: vk::Format,
    msaa: u32,
}

impl VkFrame for Vulkan<'_> {
    fn declare<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        image: ImageHandle,
        extent: vk::Extent2D,
        time: FrameTime,
    ) -> Result<ImageHandle> {
        let s = self.sample;
        let map = match &s.shadow_2d {
            Some(p) => Some(shadow::add_light_shadow(graph, &self.scene, p)?),
            None => None,
        };
        let cube = match &s.shadow_cube {
            Some(p) => Some(shadow::add_point_shadow(graph, &self.scene, p)?),
            None => None,
        };
        let (format, samples) = (self.format, self.msaa);
        let env = match (&s.environment, &self.capture) {
            (Some((c, drawn)), Some(phong)) => {
                let c = CubeCapture { format, ..*c };
                Some(cube_capture::add_environment(
                    graph,
                    &self.scene,
                    phong,
                    &c,
                    drawn,
                )?)
            }
            _ => None,
        };
        let target = msaa::Target::new(image, format, extent, samples);
        let params = LitParams {
            env,
            clear: s.clear,
            name: s.pass,
            sky: self.sky.as_ref(),
            lights: s.lights.map(|l| l(time)),
            ..LitParams::new(target, (s.view)(extent, time))
        };
        let shadows = Shadows {
            map_2d: map.as_ref(),
            cube: cube.as_ref(),
        };
        lit::add_lit_pass(graph, &self.scene, &self.phong, &params, shadows)
    }
}

struct Soft<'s> {
    sample: &'s LitSample<'s>,
    sky: Option<SkyCube>,
    scene: SoftLitScene,
    msaa: u32,
}

impl SoftFrame for Soft<'_> {
    fn render(
        &self,
        width: u32,
        height: u32,
        time: FrameTime,
        passes: &mut PassTimes,
    ) -> Result<Vec<u8>> {
        let s = self.sample;
        let map = match &s.shadow_2d {
            Some(p) => {
                Some(passes.time("shadow map", || shadow::light_shadow_soft(&self.scene, p))?)
            }
            None => None,
        };
        let cube = match &s.shadow_cube {
            Some(p) => {
                Some(passes.time("cube shadow", || shadow::point_shadow_soft(&self.scene, p))?)
            }
            None => None,
        };
        let env = match &s.environment {
            Some((c, drawn)) => Some(cube_capture::environment_soft(
                &self.scene,
                c,
                drawn,
                |name, draw| passes.time(name, draw),
            )?),
            None => None,
        };
        let view = (s.view)(vk::Extent2D { width, height }, time);
        let params = SoftLitParams {
            env: env.as_ref(),
            clear: s.clear,
            front: lit::soft_front_face(s.front),
            sky: self.sky.as_ref(),
            lights: s.lights.map(|l| l(time)),
            ..SoftLitParams::new(width, height, self.msaa, view)
        };
        let shadows = SoftShadows {
            map_2d: map.as_ref(),
            cube: cube.as_ref(),
        };
        let target = passes.time(s.pass, || lit::draw_lit_soft(&self.scene, &params, shadows))?;
        passes.time("resolve", || Ok(msaa::resolve_srgb(&target)))
    }
}
