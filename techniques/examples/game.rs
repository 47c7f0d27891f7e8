//! A game's frame loop on the public API: load a glTF scene, stand it on a floor, light it
//! with a spot light that casts a shadow, draw a sky box behind it, 4x MSAA, in a window.
//!
//! ```text
//! cargo run --release -p techniques --example game -- [--model PATH] [--frames N] [--validation]
//! ```
//!
//! Drag to orbit, wheel to zoom, Esc to quit. Each frame is two technique calls on the
//! render graph: the spot's shadow map, then the lit pass (sky first) that reads it; the
//! graph orders them, derives every barrier and resolves the 4x target into the window.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::window::{self, OrbitCamera, WindowArgs, WindowScene};
use app::{frames::FrameArgs, CommonArgs, InputError};
use clap::Parser;
use engine::glam::{Mat4, Vec3};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{LightKind, SamplerDesc, Scene};
use engine::{executor::Graph, graph::ImageHandle, vk, Context};
use std::process::ExitCode;
use techniques::lit::{self, LitParams, Shadows};
use techniques::phong::{Effects, PhongPass};
use techniques::shadow::{self, ShadowParams};
use techniques::{msaa, sky, LitScene, SceneLight, View, VkLitScene};

#[derive(Parser, Debug)]
#[command(about = "A glTF scene with a spot shadow, a sky box and 4x MSAA, in a window")]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    window: WindowArgs,
    /// The scene: .gltf or .glb.
    #[arg(
        long,
        default_value = "../shared/fixtures/gltf/CesiumMan/glTF-Binary/CesiumMan.glb"
    )]
    model: std::path::PathBuf,
}

const MSAA: u32 = 4;

/// The model, 1.6 units tall, on a 6-unit checkered floor, under a spot light.
fn level(model: Scene) -> LitScene {
    let mut b = SceneBuilder::new("game level");
    let tiles = proc::checker("tiles", 64, 8, [190, 190, 195, 255], [110, 110, 120, 255]);
    let tiles = b.texture(tiles, SamplerDesc::default());
    let floor = b.material(proc::material("floor", Some(tiles), None, 0.8));
    let flat = Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    b.object("floor", proc::quad(6.0, 6.0, [3.0, 3.0], floor), flat);
    b.add_model(model.clone(), proc::stand_on_floor(&model.bounds(), 1.6));
    let cone = LightKind::Spot {
        inner_cone: 0.35,
        outer_cone: 0.55,
    };
    let (from, colour) = (Vec3::new(-1.5, 4.0, 2.0), [1.0, 0.95, 0.85]);
    let spot = SceneLight::aimed("spot", cone, colour, 30.0, from, Vec3::ZERO);
    LitScene::new(b.scene, vec![spot], [0.05, 0.06, 0.08])
}

/// What the game keeps on the device: the level, the lit pass's pipelines, the sky.
struct Game {
    scene: VkLitScene,
    phong: PhongPass,
    sky: sky::SkyPass,
    format: vk::Format,
}

impl WindowScene for Game {
    fn frame<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        image: ImageHandle,
        extent: vk::Extent2D,
        camera: Option<&OrbitCamera>,
    ) -> Result<()> {
        let o = camera.copied().unwrap_or_default();
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let (yaw, pitch, zoom) = (o.yaw + 0.5, 0.25 - o.pitch, 0.24 * o.distance);
        let view = View::framing(&self.scene.lit.scene, aspect, yaw, pitch, zoom);

        let map = shadow::add_spot_shadow(graph, &self.scene, &ShadowParams::default())?;
        let target = msaa::Target::new(image, self.format, extent, MSAA);
        let params = LitParams::new(target, view).with_sky(&self.sky);
        lit::add_lit_pass(
            graph,
            &self.scene,
            &self.phong,
            &params,
            Shadows::with_map(&map),
        )?;
        Ok(())
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let model = match engine::scene::load(&cli.model) {
        Ok(m) => m,
        Err(e) => return app::finish(Err(InputError(e.to_string()).into()), None),
    };
    let level = level(model);
    let (common, win, frames) = (&cli.common, &cli.window, &cli.frames);
    window::run_window("game", common, win, frames, |ctx: &Context, format| {
        let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
        Ok(Game {
            phong: PhongPass::with_effects(ctx, format, &[MSAA], Effects::SHADOW_2D, ccw)?,
            sky: sky::SkyPass::new(ctx, format, &[MSAA], 256, &sky::sky_faces(256))?,
            scene: VkLitScene::new(ctx, level)?,
            format,
        })
    })
}
