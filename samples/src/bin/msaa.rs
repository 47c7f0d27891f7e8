//! `msaa`: the same scene at 1 sample per pixel (left) and with 4x multisampling
//! (right), each with an inset magnifying the same edge 8x. The 4x pass renders into
//! transient multisampled colour and depth that the graph resolves at the end of the
//! pass; a compose pass puts both images side by side.
//! See samples/msaa/README.md.

#![forbid(unsafe_code)]

use anyhow::{anyhow, Result};
use app::frames::FrameArgs;
use app::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use app::window::WindowArgs;
use app::CommonArgs;
use clap::Parser;
use engine::binding::ShaderBind;
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::glam::{Mat4, Quat, Vec3};
use engine::graph::{ClearValue, ImageDesc, ImageHandle, ShaderStage};
use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{DrawItem, LightKind, SamplerDesc, Scene};
use engine::{vk, Context};
use std::process::ExitCode;
use techniques::phong::{self as sp, PhongPass, SceneLight, SoftScene, View, VkScene};

/// 1x against 4x MSAA.
#[derive(Parser, Debug)]
#[command(
    about = "Draws one scene at 1x and at 4x MSAA side by side, with magnified edges, and writes a PNG"
)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    window: WindowArgs,
    /// `--msaa` sets the right-hand image's sample count (the left one is always 1x).
    #[command(flatten)]
    scene: SceneArgs,
    /// Leave out the labels ("1x", "4x MSAA") at the top of each half.
    #[arg(long)]
    no_labels: bool,
}

const CLEAR: [f32; 4] = [0.02, 0.02, 0.03, 0.0];
const AMBIENT: [f32; 3] = [0.05, 0.05, 0.06];
/// Magnification of the insets.
const ZOOM: i32 = 8;

/// A chequered floor, a ball and a fan of thin slanted bars: edges at every angle.
fn build_scene() -> Scene {
    let mut b = SceneBuilder::new("msaa (procedural)");
    let trilinear = SamplerDesc::default();
    let floor_tex = b.texture(
        proc::checker("floor", 128, 8, [210, 210, 200, 255], [60, 70, 90, 255]),
        trilinear,
    );
    let floor = b.material(proc::material("floor", Some(floor_tex), None, 0.8));
    let bars = b.material(engine::scene::Material {
        base_color_factor: [0.9, 0.35, 0.1, 1.0],
        double_sided: true,
        ..proc::material("bars", None, None, 0.4)
    });
    let ball = b.material(engine::scene::Material {
        base_color_factor: [0.2, 0.5, 0.9, 1.0],
        ..proc::material("ball", None, None, 0.25)
    });
    b.object(
        "floor",
        proc::quad(6.0, 6.0, [3.0, 3.0], floor),
        Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    );
    b.object(
        "ball",
        proc::sphere(0.5, 32, [1.0, 1.0], ball),
        Mat4::from_translation(Vec3::new(0.6, 0.5, 0.2)),
    );
    for i in 0..7 {
        let angle = -0.9 + i as f32 * 0.3;
        let t = Mat4::from_rotation_translation(
            Quat::from_rotation_z(angle),
            Vec3::new(-1.2 + i as f32 * 0.22, 0.8, -0.4),
        );
        b.object(
            &format!("bar {i}"),
            proc::quad(0.05, 1.6, [1.0, 1.0], bars),
            t,
        );
    }
    b.scene
}

fn lights() -> Vec<SceneLight> {
    vec![
        SceneLight::aimed(
            "sun",
            LightKind::Directional,
            [1.0, 0.95, 0.9],
            1.6,
            Vec3::new(1.0, 3.0, 2.0),
            Vec3::ZERO,
        ),
        SceneLight::new(
            "fill",
            LightKind::Point,
            [0.5, 0.6, 1.0],
            2.0,
            Mat4::from_translation(Vec3::new(-2.0, 1.5, 1.5)),
        ),
    ]
}

/// Where the insets sit and what they magnify, for an image of `w` x `h`.
fn compose_params(w: u32, h: u32) -> [[i32; 4]; 3] {
    let (w, h) = (w as i32, h as i32);
    let inset = [w / 20, h - h * 2 / 5 - h / 20, w * 2 / 5, h * 2 / 5];
    // The crop: the inset's size divided by the zoom, around the bars' upper ends.
    let crop = [w * 30 / 100, h * 22 / 100, ZOOM, 0];
    [[w, h, 0, 0], crop, inset]
}

/// Shared by both backends.
struct Frame {
    scene: Scene,
    items: Vec<DrawItem>,
    right_samples: u32,
}

impl Frame {
    fn data(&self, extent: vk::Extent2D, time: FrameTime) -> Result<techniques::phong::FrameData> {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let (yaw, pitch) = time
            .orbit
            .map_or((0.3, 0.35), |o| (0.3 + o.yaw, 0.35 - o.pitch));
        let eye = Vec3::new(0.0, 0.5, 0.0)
            + Vec3::new(
                pitch.cos() * yaw.sin(),
                pitch.sin(),
                pitch.cos() * yaw.cos(),
            ) * 3.6;
        let view = View::look_at(
            eye,
            Vec3::new(0.0, 0.5, 0.0),
            45f32.to_radians(),
            aspect,
            0.1,
            20.0,
        );
        sp::frame_data(&view, AMBIENT, &lights())
    }
}

struct Vulkan<'f> {
    frame: &'f Frame,
    phong: PhongPass,
    gpu: VkScene,
    compose: Pipeline,
    nearest: Sampler,
    format: vk::Format,
}

impl VkFrame for Vulkan<'_> {
    fn declare<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        target: ImageHandle,
        extent: vk::Extent2D,
        time: FrameTime,
    ) -> Result<ImageHandle> {
        if extent.width < 2 * 16 || extent.height < 16 {
            return Err(anyhow!(
                "msaa needs at least 32x16 pixels, got {}x{}",
                extent.width,
                extent.height
            ));
        }
        let half = vk::Extent2D {
            width: extent.width / 2,
            height: extent.height,
        };
        let block = sp::add_frame_block_pass(graph, "frame block", self.frame.data(half, time)?)?;
        let f = self.frame;
        let mut images = Vec::new();
        for (name, samples) in [("scene 1x", 1), ("scene msaa", f.right_samples)] {
            let image =
                graph.create_image(name, ImageDesc::new(self.format, half.width, half.height));
            let out = sp::add_scene_pass(
                graph,
                name,
                image,
                self.format,
                half,
                samples,
                CLEAR,
                |pass| self.phong.declare(pass, &sp::PhongInputs::new(block)),
                move |cmd, reads| {
                    let (phong, gpu) = (&self.phong, &self.gpu);
                    sp::record_scene(cmd, phong, gpu, &f.scene, &reads, &f.items, samples)
                },
            )?;
            images.push(out);
        }
        let (left, right) = (images[0], images[1]);
        let mut pass = graph.add_pass("compose");
        let left = pass.sampled(left, ShaderStage::Fragment)?;
        let right = pass.sampled(right, ShaderStage::Fragment)?;
        let out = pass.color_attachment(target, Some(ClearValue::Color([0.0; 4])))?;
        let push: [[i32; 4]; 3] = compose_params(half.width, half.height);
        pass.render(move |cmd| {
            cmd.bind_graphics_pipeline(&self.compose);
            cmd.bind_set(
                &self.compose,
                0,
                &[
                    ShaderBind::Sampled(0, left, &self.nearest),
                    ShaderBind::Sampled(1, right, &self.nearest),
                ],
            )?;
            cmd.push_constants(&self.compose, vk::ShaderStageFlags::FRAGMENT, 0, &push)?;
            cmd.draw(3, 1, 0, 0);
            Ok(())
        });
        Ok(out)
    }
}

impl<'f> Vulkan<'f> {
    fn new(ctx: &Context, frame: &'f Frame, format: vk::Format) -> Result<Self> {
        let vs = probekit::shaders::FULLSCREEN_VERT.words();
        let fs = samples::shaders::COMPOSE_INSETS_FRAG.words();
        // The layout (two samplers, the push block) comes from the shaders.
        let d = GraphicsPipelineDesc::reflected("compose", &vs, Some(&fs), format);
        Ok(Vulkan {
            frame,
            phong: PhongPass::new(ctx, format, &[1, frame.right_samples])?,
            gpu: VkScene::upload(ctx, &frame.scene, true)?,
            compose: Pipeline::graphics(ctx, &d)?,
            nearest: Sampler::new(
                ctx,
                "compose nearest",
                vk::Filter::NEAREST,
                vk::SamplerAddressMode::CLAMP_TO_EDGE,
            )?,
            format,
        })
    }
}

/// Twin of `compose_insets.frag`: `left` and `right` are `w` x `h` RGBA8 images.
fn compose_soft(left: &[u8], right: &[u8], w: u32, h: u32) -> Vec<u8> {
    let [_, crop, inset] = compose_params(w, h);
    let (wi, hi) = (w as i32, h as i32);
    let mut out = Vec::with_capacity((w * 2 * h * 4) as usize);
    for y in 0..hi {
        for x in 0..2 * wi {
            let is_right = x >= wi;
            let local = (if is_right { x - wi } else { x }, y);
            let from = (local.0 - inset[0], local.1 - inset[1]);
            let inside = from.0 >= 0 && from.1 >= 0 && from.0 < inset[2] && from.1 < inset[3];
            let frame = from.0 >= -1
                && from.1 >= -1
                && from.0 < inset[2] + 1
                && from.1 < inset[3] + 1
                && !inside;
            let src = if inside {
                (crop[0] + from.0 / crop[2], crop[1] + from.1 / crop[2])
            } else {
                local
            };
            // texelFetch outside the image returns 0 on lavapipe (robust access); the
            // crop stays inside for every size this sample accepts.
            let i = ((src.1.clamp(0, hi - 1) * wi + src.0.clamp(0, wi - 1)) * 4) as usize;
            let img = if is_right { right } else { left };
            if frame {
                out.extend_from_slice(&[255; 4]);
            } else {
                out.extend_from_slice(&img[i..i + 4]);
            }
        }
    }
    out
}

struct Soft<'f> {
    frame: &'f Frame,
    soft: SoftScene,
}

impl SoftFrame for Soft<'_> {
    fn render(
        &self,
        width: u32,
        height: u32,
        time: FrameTime,
        passes: &mut PassTimes,
    ) -> Result<Vec<u8>> {
        let (w, h) = (width / 2, height);
        if w < 16 || h < 16 {
            return Err(anyhow!(
                "msaa needs at least 32x16 pixels, got {width}x{height}"
            ));
        }
        let data = self.frame.data(
            vk::Extent2D {
                width: w,
                height: h,
            },
            time,
        )?;
        let f = self.frame;
        let mut halves = Vec::new();
        for (name, samples) in [("scene 1x", 1), ("scene msaa", f.right_samples)] {
            let mut t = sp::soft_target(w, h, samples, CLEAR)?;
            passes.time(name, || {
                sp::draw_scene_soft(&mut t, &f.scene, &self.soft, &data, &f.items, true, None)
            })?;
            halves.push(passes.time(&format!("{name} resolve"), || Ok(sp::resolve_srgb(&t)))?);
        }
        let mut out = passes.time("compose", || Ok(compose_soft(&halves[0], &halves[1], w, h)))?;
        if width % 2 == 1 {
            // The Vulkan target's last column is outside both halves: cleared to 0.
            let mut padded = Vec::with_capacity((width * height * 4) as usize);
            for row in out.chunks_exact((w * 2 * 4) as usize) {
                padded.extend_from_slice(row);
                padded.extend_from_slice(&[0; 4]);
            }
            out = padded;
        }
        Ok(out)
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let scene = build_scene();
    let frame = Frame {
        items: scene.draw_items(),
        scene,
        right_samples: cli.scene.msaa,
    };
    let labels = if cli.no_labels {
        Vec::new()
    } else {
        vec!["1x".to_owned(), format!("{}x MSAA", cli.scene.msaa)]
    };
    scene_app::run_labelled(
        "msaa",
        &cli.common,
        &cli.frames,
        &cli.window,
        &cli.scene,
        &labels,
        |ctx: &Context, format| Vulkan::new(ctx, &frame, format),
        || {
            Ok(Soft {
                frame: &frame,
                soft: SoftScene::new(&frame.scene)?,
            })
        },
    )
}
