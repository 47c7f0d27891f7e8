//! `gltf_viewer`: loads a glTF 2.0 model (`.gltf` with files, embedded, or `.glb`) and
//! draws it with the normal-mapped Phong pass, framed from its bounds unless the file
//! gives a camera, lit by the file's lights or a four-light rig.
//! See samples/gltf_viewer/README.md.

#![forbid(unsafe_code)]

use anyhow::{Context as _, Result};
use app::frames::FrameArgs;
use app::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use app::window::WindowArgs;
use app::{CommonArgs, InputError};
use clap::Parser;
use engine::executor::Graph;
use engine::graph::ImageHandle;
use engine::{vk, Context};
use std::path::PathBuf;
use std::process::ExitCode;
use techniques::lit::{self, LitParams, SoftLitParams};
use techniques::phong::{self as sp, PhongPass, View};
use techniques::{msaa, LitScene, SoftLitScene, VkLitScene};

/// Views a glTF model.
#[derive(Parser, Debug)]
#[command(about = "Draws a glTF 2.0 model with the normal-mapped Phong pass and writes a PNG")]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    window: WindowArgs,
    #[command(flatten)]
    scene: SceneArgs,
    /// The model: .gltf or .glb.
    #[arg(long, value_name = "PATH")]
    model: PathBuf,
    /// Turn the default view about the vertical axis by DEGREES.
    #[arg(
        long,
        value_name = "DEGREES",
        default_value_t = 30.0,
        allow_hyphen_values = true
    )]
    yaw: f32,
}

/// The background, linear.
const CLEAR: [f32; 4] = [0.05, 0.06, 0.08, 0.0];
/// Ambient light, linear.
const AMBIENT: [f32; 3] = [0.08, 0.08, 0.1];

/// What both backends share: the model, its draws and lights, and the view's yaw.
struct Model {
    lit: LitScene,
    yaw: f32,
}

impl Model {
    fn load(cli: &Cli) -> Result<Model> {
        // A bad file is bad input (exit status 2), with the loader's file and glTF path.
        let scene = engine::scene::load(&cli.model).map_err(|e| InputError(e.to_string()))?;
        for note in &scene.notes {
            eprintln!("note: {}: {note}", cli.model.display());
        }
        if scene.draw_items().is_empty() {
            return Err(InputError(format!(
                "{}: the default scene draws no meshes",
                cli.model.display()
            ))
            .into());
        }
        let mut lights = sp::scene_lights(&scene);
        if lights.is_empty() {
            lights = sp::default_lights(&scene);
        }
        if lights.len() > techniques::phong::MAX_LIGHTS {
            eprintln!(
                "note: {}: {} lights; the Phong pass takes the first {}",
                cli.model.display(),
                lights.len(),
                techniques::phong::MAX_LIGHTS
            );
            lights.truncate(techniques::phong::MAX_LIGHTS);
        }
        Ok(Model {
            lit: LitScene::new(scene, lights, AMBIENT),
            yaw: cli.yaw.to_radians(),
        })
    }

    fn view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let scene = &self.lit.scene;
        match time.orbit {
            Some(o) => View::framing(scene, aspect, self.yaw + o.yaw, -o.pitch, o.distance / 2.5),
            None => View::from_scene_camera(scene, aspect)
                .unwrap_or_else(|| View::framing(scene, aspect, self.yaw, 0.25, 1.0)),
        }
    }
}

struct Vulkan<'m> {
    model: &'m Model,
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
        let (format, samples) = (self.format, self.msaa);
        let target = msaa::Target {
            image,
            layer: None,
            format,
            extent,
            samples,
        };
        let params = LitParams {
            clear: CLEAR,
            name: "model",
            ..LitParams::new(target, self.model.view(extent, time))
        };
        let none = lit::Shadows::default();
        lit::add_lit_pass(graph, &self.scene, &self.phong, &params, none)
    }
}

struct Soft<'m> {
    model: &'m Model,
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
        let view = self.model.view(vk::Extent2D { width, height }, time);
        let params = SoftLitParams {
            clear: CLEAR,
            ..SoftLitParams::new(width, height, self.msaa, view)
        };
        let none = lit::SoftShadows::default();
        let target = passes.time("model", || lit::draw_lit_soft(&self.scene, &params, none))?;
        passes.time("resolve", || Ok(msaa::resolve_srgb(&target)))
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let model = match Model::load(&cli) {
        Ok(m) => m,
        Err(e) => return app::finish(Err(e), None),
    };
    let msaa = cli.scene.msaa;
    scene_app::run(
        "gltf_viewer",
        &cli.common,
        &cli.frames,
        &cli.window,
        &cli.scene,
        |ctx: &Context, format| {
            Ok(Vulkan {
                model: &model,
                scene: VkLitScene::new(ctx, model.lit.clone())?,
                phong: PhongPass::new(ctx, format, &[msaa])?,
                format,
                msaa,
            })
        },
        || {
            Ok(Soft {
                model: &model,
                scene: SoftLitScene::new(model.lit.clone()).context("preparing textures")?,
                msaa,
            })
        },
    )
}
