//! `shadow_omni`: a point light's omnidirectional shadow. Six depth-only passes render
//! the scene from the light into the six faces of a `D16_UNORM` cube map (90-degree
//! frusta, each pass writing one face through a single-layer view); the Phong pass looks
//! the cube up along the direction from the light and compares the point's own depth in
//! that face. See samples/shadow_omni/README.md.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::lit_sample::{self, LitSample};
use app::scene_app::{FrameTime, SceneArgs};
use app::window::WindowArgs;
use app::{CommonArgs, InputError};
use clap::Parser;
use engine::glam::{Mat4, Vec3};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{LightKind, Material, SamplerDesc, Scene};
use engine::vk;
use std::path::PathBuf;
use std::process::ExitCode;
use techniques::phong::{SceneLight, View};
use techniques::shadow::{
    self, Bias, CubeShadowParams, OMNI_LIGHT as LIGHT, OMNI_OCCLUDERS as OCCLUDERS,
};
use techniques::LitScene;

/// Omnidirectional shadows from a point light.
#[derive(Parser, Debug)]
#[command(about = "Draws a room lit by a point light with a cube shadow map and writes a PNG")]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    window: WindowArgs,
    #[command(flatten)]
    scene: SceneArgs,
    /// Texels along each cube face's side.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(16..=4096))]
    shadow_size: u32,
    /// Depth bias "CONSTANT,SLOPE" of the six face passes.
    #[arg(long, value_name = "C,S", default_value = "2,2", value_parser = shadow::parse_bias, allow_hyphen_values = true)]
    bias: Bias,
    /// A glTF model to stand in the room next to the light.
    #[arg(long)]
    model: Option<PathBuf>,
    /// The orientation test's view: from the light along this axis (+x, -x, +y, -y, +z,
    /// -z) with a 90-degree field of view; the six occluders cast shadows but are not
    /// drawn.
    #[arg(long, hide = true, value_parser = parse_axis, allow_hyphen_values = true)]
    look_from_light: Option<usize>,
}

fn parse_axis(s: &str) -> Result<usize, String> {
    shadow::FACE_NAMES
        .iter()
        .position(|n| *n == s)
        .ok_or_else(|| format!("'{s}' is not one of {}", shadow::FACE_NAMES.join(", ")))
}

const CLEAR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];
const AMBIENT: [f32; 3] = [0.05, 0.05, 0.06];
/// The room: a box of these full extents, floor at y = 0.
const ROOM: Vec3 = Vec3::new(6.0, 3.0, 6.0);
/// What both backends share.
struct Frame {
    /// The room; every draw casts, `drawn` leaves the occluders out for `--look-from-light`.
    lit: LitScene,
    cube: CubeShadowParams,
    look: Option<usize>,
}

fn build_scene(model: Option<Scene>) -> (Scene, usize) {
    let mut b = SceneBuilder::new("shadow_omni (procedural)");
    let sampler = SamplerDesc::default();
    let tiles = b.texture(
        proc::checker("tiles", 64, 8, [200, 195, 185, 255], [150, 140, 130, 255]),
        sampler,
    );
    // Seen from inside: double-sided, so the inward (back) faces shade with the flipped
    // normal.
    let walls = b.material(Material {
        double_sided: true,
        ..proc::material("walls", Some(tiles), None, 0.9)
    });
    b.object(
        "room",
        proc::cuboid(ROOM, [3.0, 1.5], walls),
        Mat4::from_translation(Vec3::new(0.0, ROOM.y * 0.5, 0.0)),
    );
    let colours = [
        [0.8, 0.25, 0.2],
        [0.25, 0.7, 0.3],
        [0.25, 0.4, 0.85],
        [0.85, 0.75, 0.2],
        [0.7, 0.3, 0.75],
        [0.2, 0.75, 0.75],
    ];
    let first_occluder = b.scene.nodes.len();
    for (i, (o, c)) in OCCLUDERS.iter().zip(colours).enumerate() {
        let m = b.material(Material {
            base_color_factor: [c[0], c[1], c[2], 1.0],
            ..proc::material(&format!("occluder {i}"), None, None, 0.5)
        });
        b.object(
            &format!("occluder {}", shadow::FACE_NAMES[i]),
            proc::cuboid(Vec3::splat(0.22), [1.0, 1.0], m),
            Mat4::from_translation(LIGHT + *o),
        );
    }
    if let Some(m) = model {
        let fit = proc::stand_on_floor(&m.bounds(), 1.2);
        b.add_model(m, Mat4::from_translation(Vec3::new(1.4, 0.0, 1.2)) * fit);
    }
    (b.scene, first_occluder)
}

impl Frame {
    fn new(cli: &Cli) -> Result<Frame> {
        let model = match &cli.model {
            Some(path) => Some(engine::scene::load(path).map_err(|e| InputError(e.to_string()))?),
            None => None,
        };
        let (scene, first_occluder) = build_scene(model);
        let items = scene.draw_items();
        let occluders: Vec<usize> = (first_occluder..first_occluder + 6)
            .filter_map(|n| scene.nodes[n].mesh)
            .collect();
        let drawn = items
            .iter()
            .filter(|d| cli.look_from_light.is_none() || !occluders.contains(&d.mesh))
            .cloned()
            .collect();
        let light = SceneLight::new(
            "bulb",
            LightKind::Point,
            [1.0, 0.9, 0.75],
            5.0,
            Mat4::from_translation(LIGHT),
        );
        Ok(Frame {
            lit: LitScene {
                drawn,
                casters: items,
                ..LitScene::new(scene, vec![light], AMBIENT)
            },
            cube: CubeShadowParams {
                size: cli.shadow_size,
                bias: cli.bias,
                near: 0.05,
                far: Some(ROOM.length()),
                ..CubeShadowParams::default()
            },
            look: cli.look_from_light,
        })
    }

    fn view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        if let (Some(face), None) = (self.look, time.orbit) {
            // The cube face's own projection, so the image is that face as the shadow
            // lookup reads it (same convention, same mirror).
            let m = shadow::cube_face_matrix(face, LIGHT, 0.05, 20.0);
            return View {
                view: Mat4::IDENTITY,
                proj: m,
                eye: LIGHT,
            };
        }
        let (yaw, pitch, zoom) = time
            .orbit
            .map_or((0.5, 0.25, 1.0), |o| (o.yaw, o.pitch, o.distance / 2.5));
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        let target = Vec3::new(0.0, 1.2, 0.0);
        View::look_at(
            target + dir * 2.7 * zoom,
            target,
            75f32.to_radians(),
            aspect,
            0.05,
            30.0,
        )
    }

    /// The camera pass's winding: the test's face view is mirrored like the faces.
    fn front(&self) -> vk::FrontFace {
        if self.look.is_some() {
            vk::FrontFace::CLOCKWISE
        } else {
            vk::FrontFace::COUNTER_CLOCKWISE
        }
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let frame = match Frame::new(&cli) {
        Ok(f) => f,
        Err(e) => return app::finish(Err(e), None),
    };
    let view = |extent, time| frame.view(extent, time);
    let sample = LitSample {
        shadow_cube: Some(frame.cube),
        front: frame.front(),
        ..LitSample::new(frame.lit.clone(), "phong + cube shadow", CLEAR, &view)
    };
    let (common, frames, window) = (&cli.common, &cli.frames, &cli.window);
    lit_sample::run("shadow_omni", common, frames, window, &cli.scene, &sample)
}
