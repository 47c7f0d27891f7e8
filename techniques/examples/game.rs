//! A game's frame loop on the public API: load a glTF scene, stand it on a floor, light it
//! with a spot light that casts a shadow, draw a sky box behind it, 4x MSAA, in a window.
//!
//! ```text
//! cargo run --release -p techniques --example game -- [--model PATH] [--frames N] [--validation]
//! ```
//!
//! Drag to orbit, wheel to zoom, Esc to quit. Each frame declares its passes on the render
//! graph (the frame's uniforms, the spot's shadow map, the sky and the lit scene in one
//! 4x pass); the graph orders them, derives every barrier and resolves into the window.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::{frames::FrameArgs, window, window::OrbitCamera, window::WindowScene};
use app::{window::WindowArgs, CommonArgs, InputError};
use clap::Parser;
use engine::glam::{Mat4, Vec3};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{DrawItem, LightKind, SamplerDesc, Scene};
use engine::{descriptors::Sampler, executor::Graph, graph::ImageHandle, resources::ImageDesc};
use engine::{vk, Context};
use std::process::ExitCode;
use techniques::phong::{self, Effects, PhongPass, ScenePassTarget, VkFx, VkScene};
use techniques::shadow::{self, ShadowBlock, ShadowDraws, ShadowPipeline};
use techniques::{sky, sky::SkyPass, SceneLight, View};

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
const SHADOW_SIZE: u32 = 2048;

/// What the game keeps on the device, built once for the window's format.
struct Game {
    scene: Scene,
    items: Vec<DrawItem>,
    light: SceneLight,
    light_matrix: Mat4,
    format: vk::Format,
    gpu: VkScene,
    lit: PhongPass,
    caster: ShadowPipeline,
    shadow_sampler: Sampler,
    sky: SkyPass,
}

/// The model, scaled to 1.6 units tall, on a 6-unit checkered floor.
fn level(model: Scene) -> Scene {
    let mut b = SceneBuilder::new("game level");
    let tiles = proc::checker("tiles", 64, 8, [190, 190, 195, 255], [110, 110, 120, 255]);
    let tiles = b.texture(tiles, SamplerDesc::default());
    let floor = b.material(proc::material("floor", Some(tiles), None, 0.8));
    let flat = Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    b.object("floor", proc::quad(6.0, 6.0, [3.0, 3.0], floor), flat);
    let fit = proc::stand_on_floor(&model.bounds(), 1.6);
    b.add_model(model, fit);
    b.scene
}

impl Game {
    fn new(ctx: &Context, format: vk::Format, scene: Scene) -> Result<Game> {
        let cone = LightKind::Spot {
            inner_cone: 0.35,
            outer_cone: 0.55,
        };
        let from = Vec3::new(-1.5, 4.0, 2.0);
        let light = SceneLight::aimed("spot", cone, [1.0, 0.95, 0.85], 30.0, from, Vec3::ZERO);
        let effects = Effects {
            shadow_2d: true,
            ..Effects::NONE
        };
        let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
        Ok(Game {
            items: scene.draw_items(),
            light_matrix: shadow::light_matrix(&light, &scene.bounds())?,
            gpu: VkScene::upload(ctx, &scene, true)?,
            lit: PhongPass::with_effects(ctx, format, &[MSAA], effects, ccw)?,
            caster: ShadowPipeline::new(ctx)?,
            shadow_sampler: shadow::shadow_sampler(ctx, "spot shadow", true)?,
            sky: SkyPass::new(ctx, format, &[MSAA], 256, &sky::sky_faces(256))?,
            light,
            scene,
            format,
        })
    }
}

impl WindowScene for Game {
    fn frame<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        target: ImageHandle,
        extent: vk::Extent2D,
        camera: Option<&OrbitCamera>,
    ) -> Result<()> {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let o = camera.copied().unwrap_or_default();
        // Framed on the whole level (the floor), a little closer in.
        let zoom = 0.6 * o.distance / 2.5;
        let view = View::framing(&self.scene, aspect, o.yaw + 0.5, 0.25 - o.pitch, zoom);
        let lights = std::slice::from_ref(&self.light);
        let frame = phong::frame_data(&view, [0.05, 0.06, 0.08], lights)?;
        let block = phong::add_frame_block_pass(graph, "frame block", frame)?;
        let fx = ShadowBlock {
            map_2d: Some((0, self.light_matrix, SHADOW_SIZE, 1)),
            cube: None,
        };
        let fx_block = phong::add_block_pass(graph, "shadow block", fx.fx_data())?;

        let desc = ImageDesc::new(shadow::SHADOW_FORMAT, SHADOW_SIZE, SHADOW_SIZE);
        let map = graph.create_image("spot shadow map", desc);
        let (scene, items) = (&self.scene, &self.items);
        let draws = ShadowDraws {
            pipeline: &self.caster,
            gpu: &self.gpu,
            scene,
            items,
            bias: Default::default(),
        };
        let map =
            shadow::add_shadow_pass(graph, "spot shadow", map, None, self.light_matrix, draws)?;

        let at = ScenePassTarget {
            image: target,
            layer: None,
            format: self.format,
            extent,
            samples: MSAA,
        };
        let sky_push = sky::sky_push(&view, extent.width, extent.height);
        phong::add_scene_pass_at(
            graph,
            "sky + lit",
            at,
            [0.0; 4],
            &[block, fx_block],
            &[map],
            move |cmd| {
                self.sky.record(cmd, MSAA, &sky_push)?;
                let shadow_map = Some((map, &self.shadow_sampler));
                let fx = VkFx {
                    block: fx_block,
                    shadow_map,
                    shadow_cube: None,
                    env: None,
                    light_map: None,
                };
                phong::record_scene_fx(
                    cmd,
                    &self.lit,
                    &self.gpu,
                    scene,
                    block,
                    items,
                    MSAA,
                    None,
                    Some(&fx),
                )
            },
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
    let scene = level(model);
    window::run_window(
        "game",
        &cli.common,
        &cli.window,
        &cli.frames,
        |ctx, format| Game::new(ctx, format, scene),
    )
}
