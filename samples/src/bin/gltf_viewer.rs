//! `gltf_viewer`: loads a glTF 2.0 model (`.gltf` with files, embedded, or `.glb`) and
//! draws it with the normal-mapped Phong pass, framed from its bounds unless the file
//! gives a camera, lit by the file's lights or a four-light rig.
//! See samples/gltf_viewer/README.md.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::lit_sample::{self, LitSample};
use app::scene_app::{FrameTime, SceneArgs};
use app::window::WindowArgs;
use app::{CommonArgs, InputError};
use clap::Parser;
use engine::vk;
use std::path::PathBuf;
use std::process::ExitCode;
use techniques::phong::{self as sp, View};
use techniques::LitScene;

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

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let model = match Model::load(&cli) {
        Ok(m) => m,
        Err(e) => return app::finish(Err(e), None),
    };
    let view = |extent, time| model.view(extent, time);
    let sample = LitSample::new(model.lit.clone(), "model", CLEAR, &view);
    let (common, frames, window) = (&cli.common, &cli.frames, &cli.window);
    lit_sample::run("gltf_viewer", common, frames, window, &cli.scene, &sample)
}
