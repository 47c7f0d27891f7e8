//! `cubemap_reflection`: a dynamic environment map. Every frame, six passes render the
//! room from the centre of a mirror sphere into the six faces of a cube map (90-degree
//! frusta, the sphere itself left out); then the Phong pass draws the sphere looking the
//! cube up with the reflected view vector, blended by the material's reflectivity.
//! See samples/cubemap_reflection/README.md.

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
use engine::scene::{DrawItem, LightKind, Material, SamplerDesc, Scene};
use engine::vk;
use std::path::PathBuf;
use std::process::ExitCode;
use techniques::cube_capture::CubeCapture;
use techniques::phong::{SceneLight, Surface, View, COLOR_FORMAT};
use techniques::shadow::{CUBE_FACES, FACE_NAMES};
use techniques::LitScene;

/// A mirror sphere reflecting its room through a cube map captured every frame.
#[derive(Parser, Debug)]
#[command(
    about = "Draws a mirror sphere reflecting a room through a dynamic cube map and writes a PNG"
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
    /// Texels along each face of the environment map.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(8..=2048))]
    env_size: u32,
    /// How much of the sphere's colour is the reflection (0 to 1).
    #[arg(long, default_value_t = 0.9, value_parser = parse_unit)]
    reflectivity: f32,
    /// A glTF model to stand in the room, reflected by the sphere.
    #[arg(long)]
    model: Option<PathBuf>,
    /// The reflection test's room: six walls of six flat (unlit) colours around a
    /// perfect mirror, seen from (0, 0, 2.2) with a 60-degree field of view.
    #[arg(long, hide = true)]
    six_walls: bool,
}

fn parse_unit(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("'{s}' is not a number from 0 to 1")),
    }
}

const CLEAR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];
const AMBIENT: [f32; 3] = [0.08, 0.08, 0.09];
/// The mirror sphere's centre: the cube map's viewpoint.
const CENTRE: Vec3 = Vec3::new(0.0, 0.8, 0.0);

/// The six walls' colours in the test room, in face order (+x, -x, +y, -y, +z, -z).
pub const WALLS: [[f32; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 1.0, 0.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
];

/// What both backends share.
struct Frame {
    /// The room and the sphere, with the mirror's surface.
    lit: LitScene,
    /// Everything but the sphere: what its environment map sees.
    around: Vec<DrawItem>,
    size: u32,
    six_walls: bool,
}

fn build_scene(cli: &Cli, model: Option<Scene>) -> (Scene, usize, Vec<Surface>) {
    let mut b = SceneBuilder::new("cubemap_reflection (procedural)");
    let mirror = b.material(Material {
        base_color_factor: [0.9, 0.9, 0.95, 1.0],
        ..proc::material("mirror", None, None, 0.15)
    });
    let mut surfaces = vec![Surface::default(); mirror + 1];
    surfaces[mirror].reflectivity = if cli.six_walls { 1.0 } else { cli.reflectivity };
    if cli.six_walls {
        // Six quads facing inwards, 3 from the centre, unlit flat colours.
        for (f, c) in WALLS.iter().enumerate() {
            let m = b.material(Material {
                base_color_factor: [c[0], c[1], c[2], 1.0],
                unlit: true,
                double_sided: true,
                metallic: 0.0,
                ..Material::default()
            });
            let (ma, _, _) = CUBE_FACES[f];
            let to_wall = Mat4::from_quat(engine::glam::Quat::from_rotation_arc(Vec3::Z, -ma));
            b.object(
                &format!("wall {}", FACE_NAMES[f]),
                proc::quad(6.0, 6.0, [1.0, 1.0], m),
                Mat4::from_translation(ma * 3.0) * to_wall,
            );
        }
        let sphere = b.object(
            "mirror",
            proc::sphere(0.5, 64, [1.0, 1.0], mirror),
            Mat4::IDENTITY,
        );
        return (b.scene, sphere, surfaces);
    }
    let sampler = SamplerDesc::default();
    let tiles = b.texture(
        proc::checker("tiles", 64, 8, [220, 215, 200, 255], [70, 60, 55, 255]),
        sampler,
    );
    let bricks = b.texture(proc::brick_normal_map(), sampler);
    let floor = b.material(proc::material("floor", Some(tiles), None, 0.7));
    let wall = |b: &mut SceneBuilder, name: &str, c: [f32; 3]| {
        b.material(Material {
            base_color_factor: [c[0], c[1], c[2], 1.0],
            double_sided: true,
            ..proc::material(name, None, Some(bricks), 0.8)
        })
    };
    let walls = [
        wall(&mut b, "red wall", [0.7, 0.2, 0.15]),
        wall(&mut b, "green wall", [0.2, 0.6, 0.25]),
        wall(&mut b, "blue wall", [0.2, 0.3, 0.7]),
        wall(&mut b, "cream wall", [0.8, 0.75, 0.6]),
    ];
    b.object(
        "floor",
        proc::quad(8.0, 8.0, [4.0, 4.0], floor),
        Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    );
    for (i, m) in walls.iter().enumerate() {
        let angle = i as f32 * std::f32::consts::FRAC_PI_2;
        b.object(
            &format!("wall {i}"),
            proc::quad(8.0, 3.0, [4.0, 1.5], *m),
            Mat4::from_rotation_y(angle) * Mat4::from_translation(Vec3::new(0.0, 1.5, -4.0)),
        );
    }
    let gold = b.material(Material {
        base_color_factor: [0.9, 0.7, 0.2, 1.0],
        ..proc::material("gold", None, None, 0.3)
    });
    let teal = b.material(Material {
        base_color_factor: [0.1, 0.6, 0.6, 1.0],
        ..proc::material("teal", None, None, 0.4)
    });
    b.object(
        "box",
        proc::cuboid(Vec3::splat(0.7), [1.0, 1.0], gold),
        Mat4::from_translation(Vec3::new(-1.6, 0.35, 0.9)) * Mat4::from_rotation_y(0.6),
    );
    b.object(
        "ball",
        proc::sphere(0.35, 32, [1.0, 1.0], teal),
        Mat4::from_translation(Vec3::new(1.5, 0.35, 1.2)),
    );
    if let Some(m) = model {
        let fit = proc::stand_on_floor(&m.bounds(), 1.4);
        b.add_model(m, Mat4::from_translation(Vec3::new(0.0, 0.0, -2.0)) * fit);
    }
    let sphere = b.object(
        "mirror",
        proc::sphere(0.6, 64, [1.0, 1.0], mirror),
        Mat4::from_translation(CENTRE),
    );
    (b.scene, sphere, surfaces)
}

impl Frame {
    fn new(cli: &Cli) -> Result<Frame> {
        let model = match &cli.model {
            Some(path) => Some(engine::scene::load(path).map_err(|e| InputError(e.to_string()))?),
            None => None,
        };
        let (scene, sphere, surfaces) = build_scene(cli, model);
        let items = scene.draw_items();
        let around = items.iter().filter(|d| d.mesh != sphere).cloned().collect();
        let lights = vec![
            SceneLight::new(
                "lamp",
                LightKind::Point,
                [1.0, 0.92, 0.8],
                9.0,
                Mat4::from_translation(Vec3::new(1.2, 2.6, 1.8)),
            ),
            SceneLight::aimed(
                "fill",
                LightKind::Directional,
                [0.5, 0.55, 0.7],
                0.4,
                Vec3::new(-1.0, 2.0, 1.0),
                Vec3::ZERO,
            ),
        ];
        Ok(Frame {
            lit: LitScene {
                surfaces,
                ..LitScene::new(scene, lights, AMBIENT)
            },
            around,
            size: cli.env_size,
            six_walls: cli.six_walls,
        })
    }

    fn centre(&self) -> Vec3 {
        if self.six_walls {
            Vec3::ZERO
        } else {
            CENTRE
        }
    }

    fn view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        if self.six_walls && time.orbit.is_none() {
            return View::look_at(
                Vec3::new(0.0, 0.0, 2.2),
                Vec3::ZERO,
                60f32.to_radians(),
                aspect,
                0.05,
                20.0,
            );
        }
        let (yaw, pitch, zoom) = time
            .orbit
            .map_or((0.3, 0.2, 1.0), |o| (o.yaw, o.pitch, o.distance / 2.5));
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        View::look_at(
            CENTRE + dir * 3.0 * zoom,
            CENTRE,
            55f32.to_radians(),
            aspect,
            0.05,
            30.0,
        )
    }

    /// The environment map: `size`² faces seen from the sphere's centre.
    fn capture(&self, format: vk::Format) -> CubeCapture {
        CubeCapture {
            far: 30.0,
            format,
            clear: CLEAR,
            ..CubeCapture::new(self.size, self.centre())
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
        environment: Some((frame.capture(COLOR_FORMAT), &frame.around)),
        ..LitSample::new(frame.lit.clone(), "phong + reflections", CLEAR, &view)
    };
    let (common, frames, window) = (&cli.common, &cli.frames, &cli.window);
    lit_sample::run(
        "cubemap_reflection",
        common,
        frames,
        window,
        &cli.scene,
        &sample,
    )
}
