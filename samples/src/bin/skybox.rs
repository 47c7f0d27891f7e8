//! `skybox`: a procedural sky (gradient, sun disc, dark ground) generated at start-up as
//! the six faces of a cube map, drawn behind a normal-mapped ball on a checkered
//! pedestal: the sky is a fullscreen triangle whose fragments look the cube map up along
//! the view direction through each pixel, then the Phong pass draws the objects over it
//! with the depth test. See samples/skybox/README.md.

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
use techniques::phong::{self as sp, SceneLight, View};
use techniques::sky;
use techniques::LitScene;

/// A sky box behind lit objects.
#[derive(Parser, Debug)]
#[command(about = "Draws a procedural sky box behind a normal-mapped ball and writes a PNG")]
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
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=4096))]
    face_size: u32,
    /// Sky only: no objects.
    #[arg(long)]
    no_objects: bool,
    /// A glTF model to stand on the pedestal in place of the ball.
    #[arg(long, conflicts_with = "no_objects")]
    model: Option<std::path::PathBuf>,
    /// Use six flat faces of six colours instead of the sky (the orientation test's).
    #[arg(long, hide = true)]
    six_colours: bool,
    /// Look along this world direction "x,y,z" (headless; default: toward the horizon
    /// and the sun).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    look: Option<Vec3>,
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = 50.0)]
    fov: f32,
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|c| c.trim().parse::<f32>().map_err(|e| format!("'{c}': {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if (x, y, z) != (0.0, 0.0, 0.0) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("'{s}' is not a non-zero direction x,y,z")),
    }
}

/// Cleared to alpha 0 (nothing covered); the sky writes alpha 1 everywhere.
const CLEAR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];
const AMBIENT: [f32; 3] = [0.06, 0.07, 0.09];
/// What the camera orbits.
const CENTER: Vec3 = Vec3::new(0.0, 0.1, 0.0);

/// The ball and its pedestal.
fn build_scene(objects: bool, model: Option<Scene>) -> Scene {
    let mut b = SceneBuilder::new("skybox (procedural)");
    if !objects {
        return b.scene;
    }
    let sampler = SamplerDesc::default();
    let bumps = b.texture(proc::bump_normal_map(), sampler);
    let ball = b.material(proc::material("bumpy ball", None, Some(bumps), 0.25));
    let tiles = b.texture(
        proc::checker("tiles", 64, 8, [200, 200, 205, 255], [60, 60, 70, 255]),
        sampler,
    );
    let floor = b.material(proc::material("pedestal", Some(tiles), None, 0.6));
    match model {
        Some(m) => {
            let fit = proc::stand_on_floor(&m.bounds(), 1.1);
            b.add_model(m, Mat4::from_translation(Vec3::new(0.0, -0.4, 0.0)) * fit);
        }
        None => {
            b.object(
                "ball",
                proc::sphere(0.55, 48, [2.0, 1.0], ball),
                Mat4::from_translation(Vec3::new(-0.55, 0.15, 0.0)),
            );
        }
    }
    b.object(
        "pedestal",
        proc::quad(2.4, 2.4, [1.0, 1.0], floor),
        Mat4::from_translation(Vec3::new(0.0, -0.4, 0.0))
            * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    );
    b.scene
}

/// The sun (a directional light from the sky's sun direction) and a cool sky fill.
fn lights() -> Vec<SceneLight> {
    let sun = sky::sun_direction();
    vec![
        SceneLight::aimed(
            "sun",
            LightKind::Directional,
            [1.0, 0.92, 0.8],
            1.6,
            sun * 10.0,
            Vec3::ZERO,
        ),
        SceneLight::aimed(
            "sky fill",
            LightKind::Directional,
            [0.45, 0.6, 1.0],
            0.35,
            Vec3::new(0.3, 1.0, 1.0),
            Vec3::ZERO,
        ),
    ]
}

/// The camera's options.
struct Frame {
    look: Option<Vec3>,
    fov: f32,
}

impl Frame {
    /// The camera: headless, 3.6 units in front of the ball looking toward -Z (the
    /// horizon, with the sun up and to the right), or along `--look` from the centre; in a
    /// window, the user's orbit.
    fn view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let fov = self.fov.to_radians();
        if let (Some(dir), None) = (self.look, time.orbit) {
            let eye = CENTER;
            let up = if dir.cross(Vec3::Y).length() < 1e-4 * dir.length() {
                Vec3::Z * -dir.y.signum()
            } else {
                Vec3::Y
            };
            return View {
                view: Mat4::look_at_rh(eye, eye + dir, up),
                proj: sp::vulkan_projection(Mat4::perspective_rh(fov, aspect, 0.1, 50.0)),
                eye,
            };
        }
        let (yaw, pitch, zoom) = time
            .orbit
            .map_or((0.0, -0.05, 1.0), |o| (o.yaw, -o.pitch, o.distance / 2.5));
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        let eye = CENTER + dir * 3.6 * zoom;
        View::look_at(eye, CENTER, fov, aspect, 0.1, 50.0)
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let model = match &cli.model {
        Some(path) => match engine::scene::load(path) {
            Ok(m) => Some(m),
            Err(e) => return app::finish(Err(app::InputError(e.to_string()).into()), None),
        },
        None => None,
    };
    let scene = build_scene(!cli.no_objects && !cli.six_colours, model);
    let faces = if cli.six_colours {
        sky::six_colour_faces(cli.face_size)
    } else {
        sky::sky_faces(cli.face_size)
    };
    let frame = Frame {
        look: cli.look,
        fov: cli.fov,
    };
    let view = |extent, time| frame.view(extent, time);
    // One render pass: the sky first (every pixel, depth untouched), then the objects
    // over it with the depth test.
    let sample = LitSample {
        sky: Some((cli.face_size, &faces)),
        ..LitSample::new(
            LitScene::new(scene, lights(), AMBIENT),
            "sky + phong",
            CLEAR,
            &view,
        )
    };
    let (common, frames, window) = (&cli.common, &cli.frames, &cli.window);
    lit_sample::run("skybox", common, frames, window, &cli.scene, &sample)
}
