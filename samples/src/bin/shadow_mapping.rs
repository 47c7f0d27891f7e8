//! `shadow_mapping`: a spot (or directional) light's 2D shadow map. A depth-only pass
//! renders the scene from the light into a `D16_UNORM` map with a dynamic depth bias;
//! the Phong pass projects each shaded point into the light's clip space and averages
//! (2r+1)² depth comparisons around it (percentage-closer filtering) through a
//! comparison sampler. See samples/shadow_mapping/README.md.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::lit_sample::{self, LitSample};
use app::scene_app::{FrameTime, SceneArgs};
use app::window::WindowArgs;
use app::{CommonArgs, InputError};
use clap::{Parser, ValueEnum};
use engine::glam::{Mat4, Vec3};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{LightKind, SamplerDesc, Scene};
use engine::vk;
use std::path::PathBuf;
use std::process::ExitCode;
use techniques::phong::{self as sp, SceneLight, View};
use techniques::shadow::{self, Bias, ShadowFilter, ShadowParams};
use techniques::LitScene;

/// Shadow mapping with a spot or directional light.
#[derive(Parser, Debug)]
#[command(
    about = "Draws objects casting shadows from a spot or directional light and writes a PNG"
)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    window: WindowArgs,
    #[command(flatten)]
    scene: SceneArgs,
    /// The light that casts the shadows.
    #[arg(long, value_enum, default_value_t = LightChoice::Spot)]
    light: LightChoice,
    /// PCF kernel: N x N comparisons one texel apart (odd, 1 to 9).
    #[arg(long, default_value_t = 3, value_parser = parse_pcf)]
    pcf: u32,
    /// Depth bias "CONSTANT,SLOPE" of the shadow pass (vkCmdSetDepthBias).
    #[arg(long, value_name = "C,S", default_value = "1.25,1.75", value_parser = shadow::parse_bias, allow_hyphen_values = true)]
    bias: Bias,
    /// No depth bias: shows shadow acne.
    #[arg(long)]
    no_bias: bool,
    /// Texels along the shadow map's side.
    #[arg(long, default_value_t = 2048, value_parser = clap::value_parser!(u32).range(16..=8192))]
    shadow_size: u32,
    /// The comparison sampler's filter: nearest (one comparison per tap) or linear (2x2
    /// comparisons per tap, bilinearly weighted).
    #[arg(long, value_enum, default_value_t = FilterChoice::Linear)]
    filter: FilterChoice,
    /// A glTF model to stand on the floor instead of the built-in objects.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Test scene: a 0.6 box above a 4 x 4 white plane, the light straight above it
    /// (symmetric), seen from straight above with an orthographic camera over [-2, 2]²
    /// (see the README's "Tests"). `--light` picks a spot or a sun.
    #[arg(long, conflicts_with_all = ["model", "test_tilted"])]
    test_box: bool,
    /// Test scene with no symmetry: a 0.6 x 0.4 x 0.3 box off the axes above the same
    /// plane, under a light tilted 28 degrees from the vertical, same camera (see the
    /// README's "Tests"). `--light` picks a spot or a sun.
    #[arg(long, conflicts_with = "model")]
    test_tilted: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LightChoice {
    Spot,
    Directional,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FilterChoice {
    Nearest,
    Linear,
}

fn parse_pcf(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if n % 2 == 1 && n <= 9 => Ok(n),
        _ => Err(format!("'{s}' is not an odd kernel size from 1 to 9")),
    }
}

const CLEAR: [f32; 4] = [0.015, 0.017, 0.022, 0.0];

/// What both backends share.
struct Frame {
    lit: LitScene,
    shadow: ShadowParams,
    /// One of the shadow tests' scenes (`--test-box`, `--test-tilted`): orthographic
    /// top-down camera.
    test: Option<shadow::ShadowTestScene>,
}

/// The floor and the objects: a box, a ball, a pillar (or `model` on the floor).
fn build_scene(model: Option<Scene>) -> Scene {
    let mut b = SceneBuilder::new("shadow_mapping (procedural)");
    let sampler = SamplerDesc::default();
    let tiles = b.texture(
        proc::checker("tiles", 64, 8, [190, 190, 195, 255], [120, 120, 130, 255]),
        sampler,
    );
    let floor = b.material(proc::material("floor", Some(tiles), None, 0.8));
    b.object(
        "floor",
        proc::quad(7.0, 7.0, [3.0, 3.0], floor),
        Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    );
    match model {
        Some(m) => {
            let fit = proc::stand_on_floor(&m.bounds(), 1.6);
            b.add_model(m, fit);
        }
        None => {
            let red = b.material(engine::scene::Material {
                base_color_factor: [0.75, 0.2, 0.15, 1.0],
                ..proc::material("red", None, None, 0.5)
            });
            let blue = b.material(engine::scene::Material {
                base_color_factor: [0.2, 0.35, 0.8, 1.0],
                ..proc::material("blue", None, None, 0.3)
            });
            let white = b.material(proc::material("white", None, None, 0.6));
            b.object(
                "box",
                proc::cuboid(Vec3::splat(0.8), [1.0, 1.0], red),
                Mat4::from_translation(Vec3::new(-0.6, 0.4, 0.3)) * Mat4::from_rotation_y(0.5),
            );
            b.object(
                "ball",
                proc::sphere(0.4, 40, [1.0, 1.0], blue),
                Mat4::from_translation(Vec3::new(0.8, 0.9, -0.2)),
            );
            b.object(
                "pillar",
                proc::cuboid(Vec3::new(0.3, 1.8, 0.3), [1.0, 1.0], white),
                Mat4::from_translation(Vec3::new(0.3, 0.9, -1.3)),
            );
        }
    }
    b.scene
}

impl Frame {
    fn new(cli: &Cli) -> Result<Frame> {
        let model = match &cli.model {
            Some(path) => {
                let m = engine::scene::load(path).map_err(|e| InputError(e.to_string()))?;
                Some(m)
            }
            None => None,
        };
        let test = if cli.test_box {
            Some(shadow::TEST_BOX)
        } else if cli.test_tilted {
            Some(shadow::TEST_TILTED)
        } else {
            None
        };
        let scene = match &test {
            Some(t) => t.scene(),
            None => build_scene(model),
        };
        let spot = LightKind::Spot {
            inner_cone: 0.42,
            outer_cone: 0.52,
        };
        let (lights, ambient) = if let Some(t) = &test {
            // White light of 1 on the plane below a spot at height 3 (9 / 3²), or a sun
            // of 1: lit floor is bright, shadowed floor has the ambient 0.1 only.
            let l = t.light(cli.light == LightChoice::Directional);
            (vec![l], [0.1; 3])
        } else {
            let from = Vec3::new(2.6, 4.2, 1.8);
            let key = match cli.light {
                LightChoice::Spot => {
                    SceneLight::aimed("spot", spot, [1.0, 0.95, 0.85], 30.0, from, Vec3::ZERO)
                }
                LightChoice::Directional => SceneLight::aimed(
                    "sun",
                    LightKind::Directional,
                    [1.0, 0.95, 0.85],
                    1.3,
                    from,
                    Vec3::ZERO,
                ),
            };
            (vec![key], [0.07, 0.075, 0.09])
        };
        Ok(Frame {
            lit: LitScene::new(scene, lights, ambient),
            shadow: ShadowParams {
                size: cli.shadow_size,
                pcf_radius: (cli.pcf - 1) / 2,
                bias: if cli.no_bias { Bias::NONE } else { cli.bias },
                filter: match cli.filter {
                    FilterChoice::Linear => ShadowFilter::Linear,
                    FilterChoice::Nearest => ShadowFilter::Nearest,
                },
                ..ShadowParams::default()
            },
            test,
        })
    }

    fn view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        if self.test.is_some() && time.orbit.is_none() {
            // Straight down, orthographic over [-2, 2]², image top = -Z.
            let eye = Vec3::new(0.0, 5.0, 0.0);
            return View {
                view: Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::NEG_Z),
                proj: sp::vulkan_projection(Mat4::orthographic_rh(-2.0, 2.0, -2.0, 2.0, 0.1, 10.0)),
                eye,
            };
        }
        let (yaw, pitch, zoom) = time
            .orbit
            .map_or((0.65, 0.55, 1.0), |o| (o.yaw, o.pitch, o.distance / 2.5));
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        let target = Vec3::new(0.0, 0.5, 0.0);
        View::look_at(
            target + dir * 5.6 * zoom,
            target,
            45f32.to_radians(),
            aspect,
            0.1,
            40.0,
        )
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
        shadow_2d: Some(frame.shadow),
        ..LitSample::new(frame.lit.clone(), "phong + shadows", CLEAR, &view)
    };
    let (common, frames, window) = (&cli.common, &cli.frames, &cli.window);
    lit_sample::run(
        "shadow_mapping",
        common,
        frames,
        window,
        &cli.scene,
        &sample,
    )
}
