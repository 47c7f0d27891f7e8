//! `render_to_texture`: a security camera. In one graph and one frame, a pass renders
//! the room from a second camera into an offscreen image; the main pass draws the room
//! again and shows that image on a monitor, an unlit quad whose base-colour texture is
//! the first pass's output. The graph orders the two passes and puts the image in the
//! right layout for each use.
//! See samples/render_to_texture/README.md.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use app::window::WindowArgs;
use app::CommonArgs;
use clap::Parser;
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3};
use engine::graph::{ImageDesc, ImageHandle};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{DrawItem, LightKind, Material, SamplerDesc, Scene};
use engine::{vk, Context};
use std::process::ExitCode;
use techniques::phong::{self as sp, LiveTexture, PhongPass, SceneLight, SoftScene, View, VkScene};
use techniques::render_to_texture;

/// Render to texture: a security-camera monitor.
#[derive(Parser, Debug)]
#[command(
    about = "Renders a room from a security camera into a texture and shows it on a monitor in the same frame; writes a PNG"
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
    /// Size of the camera's image, `WxH`.
    #[arg(long, value_name = "WxH", default_value = "320x180", value_parser = parse_size)]
    camera_size: (u32, u32),
    /// Hang a test card in the security camera's view: a white card with a red L (its
    /// foot blue) and a green square at the top right, unlit, so the monitor's content
    /// and orientation can be checked (samples/tests/monitor_orientation.rs).
    #[arg(long)]
    test_card: bool,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("'{s}' is not WxH with 16..=4096 each");
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

const CLEAR: [f32; 4] = [0.01, 0.01, 0.015, 0.0];
const AMBIENT: [f32; 3] = [0.04, 0.04, 0.05];

/// `--test-card`: the card's centre, turned 45 degrees about +Y so that its front (local
/// +Z) faces the security camera's corner, and its size (width, height).
const CARD_CENTRE: Vec3 = Vec3::new(1.2, 1.3, -0.4);
const CARD_SIZE: (f32, f32) = (1.4, 1.0);
/// The card's pattern over its white background: rectangles `[s0, t0, s1, t1]` in card
/// coordinates (s from the left edge, t from the top, both 0..1) and their linear colours.
/// Nothing in it is symmetric, so a mirrored or upside-down monitor shows another picture.
const CARD_PATTERN: [([f32; 4], [f32; 3]); 3] = [
    ([0.12, 0.12, 0.32, 0.88], [1.0, 0.0, 0.0]), // the L's bar: red
    ([0.32, 0.68, 0.72, 0.88], [0.0, 0.0, 1.0]), // the L's foot: blue
    ([0.62, 0.12, 0.88, 0.38], [0.0, 1.0, 0.0]), // a square at the top right: green
];

/// Adds the test card: a white unlit quad and, 5 mm in front of it, one unlit quad per
/// pattern rectangle (flat colours, so the image shows exact bytes).
fn add_test_card(b: &mut SceneBuilder) {
    let card =
        Mat4::from_translation(CARD_CENTRE) * Mat4::from_rotation_y(std::f32::consts::FRAC_PI_4);
    let (w, h) = CARD_SIZE;
    let mut flat = |name: &str, rgb: [f32; 3]| {
        b.material(Material {
            unlit: true,
            base_color_factor: [rgb[0], rgb[1], rgb[2], 1.0],
            ..proc::material(name, None, None, 1.0)
        })
    };
    let white = flat("card", [1.0; 3]);
    let parts: Vec<(usize, [f32; 4])> = CARD_PATTERN
        .iter()
        .map(|&(rect, rgb)| (flat("card mark", rgb), rect))
        .collect();
    b.object("test card", proc::quad(w, h, [1.0, 1.0], white), card);
    for (material, [s0, t0, s1, t1]) in parts {
        let centre = Vec3::new(
            ((s0 + s1) * 0.5 - 0.5) * w,
            (0.5 - (t0 + t1) * 0.5) * h,
            0.005,
        );
        b.object(
            "test card mark",
            proc::quad((s1 - s0) * w, (t1 - t0) * h, [1.0, 1.0], material),
            card * Mat4::from_translation(centre),
        );
    }
}

/// Indices of the scene's objects (meshes, one node each).
struct Objects {
    ball: usize,
    monitor: usize,
    bezel: usize,
    monitor_material: usize,
}

/// A floor, a brick wall, a ball and a monitor on the left wall (and the test card).
fn build_scene(test_card: bool) -> (Scene, Objects) {
    let mut b = SceneBuilder::new("render_to_texture (procedural)");
    let trilinear = SamplerDesc::default();
    let floor_tex = b.texture(
        proc::checker("floor", 128, 8, [200, 196, 186, 255], [90, 84, 78, 255]),
        trilinear,
    );
    let bricks = b.texture(proc::brick_normal_map(), trilinear);
    let floor = b.material(proc::material("floor", Some(floor_tex), None, 0.7));
    let wall = b.material(Material {
        base_color_factor: [0.55, 0.27, 0.2, 1.0],
        ..proc::material("wall", None, Some(bricks), 0.6)
    });
    let ball = b.material(Material {
        base_color_factor: [0.9, 0.75, 0.2, 1.0],
        ..proc::material("ball", None, None, 0.2)
    });
    let bezel = b.material(Material {
        base_color_factor: [0.02, 0.02, 0.02, 1.0],
        ..proc::material("bezel", None, None, 0.3)
    });
    // The screen: unlit, its base colour the camera's image, bound per frame in place of
    // its own texture (a "no signal" pattern, what it shows without a feed).
    let no_signal = b.texture(
        proc::checker("no signal", 16, 4, [20, 30, 60, 255], [40, 50, 90, 255]),
        render_to_texture::FEED_SAMPLER,
    );
    let screen = b.material(Material {
        unlit: true,
        ..proc::material("screen", Some(no_signal), None, 1.0)
    });
    let half_pi = std::f32::consts::FRAC_PI_2;
    b.object(
        "floor",
        proc::quad(6.0, 6.0, [3.0, 3.0], floor),
        Mat4::from_rotation_x(-half_pi),
    );
    b.object(
        "wall",
        proc::quad(6.0, 3.0, [3.0, 1.5], wall),
        Mat4::from_translation(Vec3::new(0.0, 1.5, -3.0)),
    );
    let ball = b.object(
        "ball",
        proc::sphere(0.45, 40, [1.0, 1.0], ball),
        Mat4::IDENTITY,
    );
    let at = Mat4::from_translation(Vec3::new(-1.6, 1.3, -1.2)) * Mat4::from_rotation_y(0.6);
    let bezel_mesh = b.object("bezel", proc::quad(1.7, 1.0, [1.0, 1.0], bezel), at);
    let monitor = b.object(
        "monitor",
        proc::quad(1.6, 0.9, [1.0, 1.0], screen),
        at * Mat4::from_translation(Vec3::new(0.0, 0.0, 0.01)),
    );
    if test_card {
        add_test_card(&mut b);
    }
    (
        b.scene,
        Objects {
            ball,
            monitor,
            bezel: bezel_mesh,
            monitor_material: screen,
        },
    )
}

fn lights() -> Vec<SceneLight> {
    let spot = LightKind::Spot {
        inner_cone: 0.3,
        outer_cone: 0.5,
    };
    vec![
        SceneLight::aimed(
            "sun",
            LightKind::Directional,
            [1.0, 0.96, 0.9],
            1.2,
            Vec3::new(2.0, 4.0, 3.0),
            Vec3::ZERO,
        ),
        SceneLight::new(
            "lamp",
            LightKind::Point,
            [1.0, 0.7, 0.4],
            3.0,
            Mat4::from_translation(Vec3::new(1.5, 2.2, 0.5)),
        ),
        SceneLight::aimed(
            "spot",
            spot,
            [0.6, 0.8, 1.0],
            14.0,
            Vec3::new(-0.5, 2.8, 1.5),
            Vec3::new(0.4, 0.0, -0.8),
        ),
    ]
    .into_iter()
    .map(|l| l.with_range(12.0))
    .collect()
}

/// Shared by both backends.
struct Frame {
    scene: Scene,
    objects: Objects,
    camera_size: (u32, u32),
}

impl Frame {
    /// This frame's draws: the ball bounces with the frame number; the security camera's
    /// pass leaves out the monitor (it cannot film the image it is being drawn into).
    fn items(&self, time: FrameTime) -> (Vec<DrawItem>, Vec<DrawItem>) {
        let t = time.index as f32 * 0.08;
        let ball = Mat4::from_translation(Vec3::new(
            0.4 * t.cos(),
            0.45 + 0.6 * (t * 1.7).sin().abs(),
            -0.8,
        ));
        let mut all = self.scene.draw_items();
        for item in &mut all {
            if item.mesh == self.objects.ball {
                item.world = ball;
            }
        }
        let camera = all
            .iter()
            .copied()
            .filter(|i| i.mesh != self.objects.monitor && i.mesh != self.objects.bezel)
            .collect();
        (all, camera)
    }

    fn main_view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let (yaw, pitch) = time
            .orbit
            .map_or((0.25, 0.3), |o| (0.25 + o.yaw, 0.3 - o.pitch));
        let target = Vec3::new(-0.3, 0.8, -1.2);
        let eye = target
            + Vec3::new(
                pitch.cos() * yaw.sin(),
                pitch.sin(),
                pitch.cos() * yaw.cos(),
            ) * 4.2;
        View::look_at(eye, target, 50f32.to_radians(), aspect, 0.1, 30.0)
    }

    /// The security camera: high in the right corner, looking at the ball's corner.
    fn camera_view(&self) -> View {
        let (w, h) = self.camera_size;
        View::look_at(
            Vec3::new(2.6, 2.6, 1.0),
            Vec3::new(0.0, 0.5, -1.2),
            55f32.to_radians(),
            w as f32 / h as f32,
            0.1,
            30.0,
        )
    }
}

struct Vulkan<'f> {
    frame: &'f Frame,
    phong: PhongPass,
    gpu: VkScene,
    screen_sampler: Sampler,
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
        let f = self.frame;
        let (all, camera_items) = f.items(time);
        let (cw, ch) = f.camera_size;
        let camera_extent = vk::Extent2D {
            width: cw,
            height: ch,
        };
        // Pass 1: the room from the security camera, into an offscreen image.
        let camera_block = sp::add_frame_block_pass(
            graph,
            "camera frame block",
            sp::frame_data(&f.camera_view(), AMBIENT, &lights())?,
        )?;
        let feed = graph.create_image("camera feed", ImageDesc::new(self.format, cw, ch));
        let feed = sp::add_scene_pass(
            graph,
            "security camera",
            feed,
            self.format,
            camera_extent,
            self.msaa,
            CLEAR,
            |pass| {
                self.phong
                    .declare(pass, &sp::PhongInputs::new(camera_block))
            },
            move |cmd, reads| {
                let (phong, gpu, msaa) = (&self.phong, &self.gpu, self.msaa);
                sp::record_scene(cmd, phong, gpu, &f.scene, &reads, &camera_items, msaa)
            },
        )?;
        // Pass 2: the room from the main camera; the monitor samples the feed.
        let main_block = sp::add_frame_block_pass(
            graph,
            "main frame block",
            sp::frame_data(&f.main_view(extent, time), AMBIENT, &lights())?,
        )?;
        let live = LiveTexture {
            material: f.objects.monitor_material,
            image: feed,
            sampler: &self.screen_sampler,
        };
        sp::add_scene_pass(
            graph,
            "room",
            target,
            self.format,
            extent,
            self.msaa,
            CLEAR,
            |pass| {
                let inputs = sp::PhongInputs {
                    live: Some(live),
                    ..sp::PhongInputs::new(main_block)
                };
                self.phong.declare(pass, &inputs)
            },
            move |cmd, reads| {
                let (phong, gpu, msaa) = (&self.phong, &self.gpu, self.msaa);
                sp::record_scene(cmd, phong, gpu, &f.scene, &reads, &all, msaa)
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
        let f = self.frame;
        let (all, camera_items) = f.items(time);
        let (cw, ch) = f.camera_size;
        let feed = passes.time("security camera", || {
            let data = sp::frame_data(&f.camera_view(), AMBIENT, &lights())?;
            let mut t = sp::soft_target(cw, ch, self.msaa, CLEAR)?;
            sp::draw_scene_soft(
                &mut t,
                &f.scene,
                &self.soft,
                &data,
                &camera_items,
                true,
                None,
            )?;
            render_to_texture::soft_feed(&t)
        })?;
        let data = sp::frame_data(
            &f.main_view(vk::Extent2D { width, height }, time),
            AMBIENT,
            &lights(),
        )?;
        let mut target = sp::soft_target(width, height, self.msaa, CLEAR)?;
        passes.time("room", || {
            sp::draw_scene_soft(
                &mut target,
                &f.scene,
                &self.soft,
                &data,
                &all,
                true,
                Some((f.objects.monitor_material, feed.bound())),
            )
        })?;
        passes.time("resolve", || Ok(sp::resolve_srgb(&target)))
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let (scene, objects) = build_scene(cli.test_card);
    let frame = Frame {
        scene,
        objects,
        camera_size: cli.camera_size,
    };
    let msaa = cli.scene.msaa;
    scene_app::run(
        "render_to_texture",
        &cli.common,
        &cli.frames,
        &cli.window,
        &cli.scene,
        |ctx: &Context, format| {
            Ok(Vulkan {
                frame: &frame,
                phong: PhongPass::new(ctx, format, &[msaa])?,
                gpu: VkScene::upload(ctx, &frame.scene, true)?,
                screen_sampler: render_to_texture::feed_sampler(ctx)?,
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
