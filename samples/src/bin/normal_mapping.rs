//! `normal_mapping`: a brick wall and a bumpy sphere, both flat-shaded geometry whose
//! detail comes from tangent-space normal maps generated at start-up, lit per pixel
//! with Blinn-Phong by four lights of three kinds; two of them move from frame to frame.
//! `--no-normal-map` draws the same frame with the maps off.
//! See samples/normal_mapping/README.md.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use app::window::WindowArgs;
use app::CommonArgs;
use clap::Parser;
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3};
use engine::graph::ImageHandle;
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{DrawItem, LightKind, SamplerDesc, Scene};
use engine::{vk, Context};
use std::process::ExitCode;
use techniques::phong::{self as sp, PhongPass, SceneLight, SoftScene, View, VkScene};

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

/// Shared by both backends.
struct Frame {
    scene: Scene,
    items: Vec<DrawItem>,
    normal_maps: bool,
}

impl Frame {
    fn data(&self, extent: vk::Extent2D, time: FrameTime) -> Result<techniques::phong::FrameData> {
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
        let view = View::look_at(
            eye,
            Vec3::new(0.0, 0.0, 0.3),
            45f32.to_radians(),
            aspect,
            0.1,
            20.0,
        );
        sp::frame_data(&view, AMBIENT, &lights(time.index))
    }
}

struct Vulkan<'f> {
    frame: &'f Frame,
    pass: PhongPass,
    gpu: VkScene,
    format: vk::Format,
    msaa: u32,
}

impl VkFrame for Vulkan<'_> {
    fn declare<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        target: ImageHandle,
        extent: vk::Extent2D,
        time: FrameTime,
    ) -> Result<ImageHandle> {
        let block = sp::add_frame_block_pass(graph, "frame block", self.frame.data(extent, time)?)?;
        let f = self.frame;
        sp::add_scene_pass(
            graph,
            "phong",
            target,
            self.format,
            extent,
            self.msaa,
            CLEAR,
            block,
            &[],
            move |cmd| {
                sp::record_scene(
                    cmd, &self.pass, &self.gpu, &f.scene, block, &f.items, self.msaa, None,
                )
            },
        )
    }
}

struct Soft<'f> {
    frame: &'f Frame,
    soft: SoftScene,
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
        let data = self.frame.data(vk::Extent2D { width, height }, time)?;
        let f = self.frame;
        // The clear is part of the pass, as the Vulkan pass's load operation is.
        let target = passes.time("phong", || {
            let mut target = sp::soft_target(width, height, self.msaa, CLEAR)?;
            sp::draw_scene_soft(
                &mut target,
                &f.scene,
                &self.soft,
                &data,
                &f.items,
                f.normal_maps,
                None,
            )?;
            Ok(target)
        })?;
        passes.time("resolve", || Ok(sp::resolve_srgb(&target)))
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let scene = build_scene();
    let frame = Frame {
        items: scene.draw_items(),
        scene,
        normal_maps: !cli.no_normal_map,
    };
    let msaa = cli.scene.msaa;
    scene_app::run(
        "normal_mapping",
        &cli.common,
        &cli.frames,
        &cli.window,
        &cli.scene,
        |ctx: &Context, format| {
            Ok(Vulkan {
                frame: &frame,
                pass: PhongPass::new(ctx, format, &[msaa])?,
                gpu: VkScene::upload(ctx, &frame.scene, frame.normal_maps)?,
                format,
                msaa,
            })
        },
        || {
            Ok(Soft {
                frame: &frame,
                soft: SoftScene::new(&frame.scene)?,
                msaa,
            })
        },
    )
}
