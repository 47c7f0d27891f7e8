//! `normal_mapping`: a brick wall and a bumpy sphere, both flat-shaded geometry whose
//! detail comes from tangent-space normal maps generated at start-up, lit per pixel
//! with Blinn-Phong by four lights of three kinds; two of them move from frame to frame.
//! `--no-normal-map` draws the same frame with the maps off.
//! See samples/normal_mapping/README.md.

#![forbid(unsafe_code)]

use app::frames::FrameArgs;
use app::lit_sample::{self, LitSample};
use app::scene_app::{FrameTime, SceneArgs};
use app::window::WindowArgs;
use app::CommonArgs;
use clap::Parser;
use engine::glam::{Mat4, Vec3};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{LightKind, SamplerDesc, Scene};
use engine::vk;
use std::process::ExitCode;
use techniques::phong::{SceneLight, View};
use techniques::LitScene;

/// Normal mapping with moving lights.
#[derive(Parser, Debug)]
#[command(about = "Draws a normal-mapped wall and sphere under moving lights and writes a PNG")]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    window: WindowArgs,
    #[command(flatten)]
    scene: SceneArgs,
    /// Draw without the normal maps (interpolated vertex normals only), to compare.
    #[arg(long)]
    no_normal_map: bool,
}

const CLEAR: [f32; 4] = [0.02, 0.02, 0.03, 0.0];
const AMBIENT: [f32; 3] = [0.03, 0.03, 0.035];

/// The wall, the sphere and their materials.
fn build_scene() -> Scene {
    let mut b = SceneBuilder::new("normal_mapping (procedural)");
    let sampler = SamplerDesc::default(); // trilinear, repeat
    let bricks_color = b.texture(
        proc::checker(
            "brick colour",
            64,
            1,
            [178, 92, 70, 255],
            [178, 92, 70, 255],
        ),
        sampler,
    );
    let bricks_normal = b.texture(proc::brick_normal_map(), sampler);
    let bumps_normal = b.texture(proc::bump_normal_map(), sampler);
    let wall_material = b.material(proc::material(
        "bricks",
        Some(bricks_color),
        Some(bricks_normal),
        0.55,
    ));
    let ball_material = b.material(proc::material("bumpy ball", None, Some(bumps_normal), 0.3));
    b.object(
        "wall",
        proc::quad(4.0, 2.5, [2.0, 1.25], wall_material),
        Mat4::IDENTITY,
    );
    b.object(
        "ball",
        proc::sphere(0.45, 48, [2.0, 1.0], ball_material),
        Mat4::from_translation(Vec3::new(0.9, -0.55, 0.6)),
    );
    b.scene
}

/// Four lights of three kinds; the two point lights circle the scene with the frame
/// number (one turn per 240 frames).
fn lights(frame: u64) -> Vec<SceneLight> {
    let angle = frame as f32 * std::f32::consts::TAU / 240.0;
    let orbit = |phase: f32, r: f32, z: f32| {
        Mat4::from_translation(Vec3::new(
            r * (angle + phase).cos(),
            0.6 * (angle + phase).sin(),
            z,
        ))
    };
    let spot = LightKind::Spot {
        inner_cone: 0.25,
        outer_cone: 0.45,
    };
    vec![
        SceneLight::aimed(
            "grazing key",
            LightKind::Directional,
            [1.0, 0.9, 0.75],
            0.6,
            Vec3::new(-3.0, 1.0, 0.6),
            Vec3::ZERO,
        ),
        SceneLight::new(
            "warm point",
            LightKind::Point,
            [1.0, 0.6, 0.3],
            0.9,
            orbit(0.0, 1.3, 0.5),
        ),
        SceneLight::new(
            "cool point",
            LightKind::Point,
            [0.35, 0.55, 1.0],
            0.7,
            orbit(3.1, 1.1, 0.8),
        ),
        SceneLight::aimed(
            "spot",
            spot,
            [1.0, 1.0, 0.9],
            4.0,
            Vec3::new(-0.8, 1.6, 2.2),
            Vec3::new(-0.8, 0.0, 0.0),
        ),
    ]
}

/// The camera: in front of the wall, or the window's orbit.
fn view(extent: vk::Extent2D, time: FrameTime) -> View {
    let aspect = extent.width as f32 / extent.height.max(1) as f32;
    let (yaw, pitch, zoom) = time
        .orbit
        .map_or((0.0, 0.0, 1.0), |o| (o.yaw, -o.pitch, o.distance / 2.5));
    let dir = Vec3::new(
        pitch.cos() * yaw.sin(),
        pitch.sin(),
        pitch.cos() * yaw.cos(),
    );
    let eye = Vec3::new(0.0, 0.0, 0.3) + dir * 3.6 * zoom;
    View::look_at(
        eye,
        Vec3::new(0.0, 0.0, 0.3),
        45f32.to_radians(),
        aspect,
        0.1,
        20.0,
    )
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let lights_at = |time: FrameTime| lights(time.index);
    let sample = LitSample {
        lights: Some(&lights_at),
        ..LitSample::new(
            LitScene {
                normal_maps: !cli.no_normal_map,
                ..LitScene::new(build_scene(), lights(0), AMBIENT)
            },
            "phong",
            CLEAR,
            &view,
        )
    };
    let (common, frames, window) = (&cli.common, &cli.frames, &cli.window);
    lit_sample::run(
        "normal_mapping",
        common,
        frames,
        window,
        &cli.scene,
        &sample,
    )
}
