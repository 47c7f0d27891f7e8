//! `sphere_mapping`: two mirror balls in front of the procedural sky of `skybox`, side by
//! side: the left one reflects the sky through its cube map (the reflected direction
//! looks the six faces up), the right one through a sphere map (one image, the picture
//! of a mirror ball, generated at start-up from the same sky for the default view).
//! `--yaw` orbits the camera while the sphere map stays the one made for the default
//! view, which shows the technique's view dependence. See samples/sphere_mapping/README.md.

#![forbid(unsafe_code)]

use anyhow::{anyhow, Result};
use app::frames::FrameArgs;
use app::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use app::window::WindowArgs;
use app::CommonArgs;
use clap::Parser;
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::glam::{Mat3, Mat4, Vec3};
use engine::graph::ImageHandle;
use engine::resources::Image;
use engine::scene::gpu::GpuScene;
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{Primitive, Scene};
use engine::{vk, Context};
use std::process::ExitCode;
use techniques::phong::{self as sp, View};
use techniques::sky;
use techniques::sky::twin::SkyCube;
use techniques::sphere_map::twin::{EnvPush, SphereMap, ENV_CUBE, ENV_SPHERE};
use techniques::sphere_map::{self, MirrorBindings, MirrorPass};

/// A cube-mapped and a sphere-mapped mirror ball side by side.
#[derive(Parser, Debug)]
#[command(
    about = "Draws two mirror balls in front of a procedural sky, reflecting it through a cube map (left) and a sphere map (right), and writes a PNG"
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
    /// Orbit the camera this many degrees about the vertical axis (the balls turn with it
    /// so they stay side by side; the sphere map stays the one made for `--map-yaw`).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    yaw: f32,
    /// The camera yaw, in degrees, the sphere map is made for (default: the default view).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    map_yaw: f32,
    /// Texels along each cube face's side.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=4096))]
    face_size: u32,
    /// Texels along the sphere map's side.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(2..=4096))]
    map_size: u32,
    /// Sample the sphere map with LINEAR instead of NEAREST (smoother; the software
    /// twin then differs from lavapipe by one step in a few pixels, see the README).
    #[arg(long)]
    linear: bool,
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = 50.0)]
    fov: f32,
    /// Use six flat faces of six colours (+X red, -X cyan, +Y green, -Y magenta, +Z blue,
    /// -Z yellow) instead of the sky, for the sky, the cube map and the sphere map alike
    /// (the geometric test's environment, samples/tests/sphere_map_faces.rs).
    #[arg(long)]
    six_colours: bool,
    /// Also write the sphere map this run made to PATH (PNG, `--map-size` square).
    #[arg(long, value_name = "PATH")]
    write_map: Option<std::path::PathBuf>,
}

/// Cleared to alpha 0 (nothing covered); the sky writes alpha 1 everywhere.
const CLEAR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];
/// What the camera orbits: the middle between the two balls.
const CENTER: Vec3 = Vec3::new(0.0, 0.1, 0.0);
/// The balls' radius and their distance from `CENTER`, to the left and right.
const RADIUS: f32 = 0.7;
const OFFSET: f32 = 0.85;
/// The camera's distance from `CENTER` and its elevation (radians; slightly below).
const DISTANCE: f32 = 3.4;
const PITCH: f32 = -0.05;

/// The eye and the view (look-at toward `CENTER`) for an orbit of `yaw` and `pitch`
/// (radians) at `distance`.
fn orbit_view(yaw: f32, pitch: f32, distance: f32, fov: f32, aspect: f32) -> View {
    let dir = Vec3::new(
        pitch.cos() * yaw.sin(),
        pitch.sin(),
        pitch.cos() * yaw.cos(),
    );
    View::look_at(CENTER + dir * distance, CENTER, fov, aspect, 0.1, 50.0)
}

/// Linear to sRGB bytes, correctly rounded, alpha 255 (as the cube faces are encoded).
fn srgb8(c: Vec3) -> [u8; 4] {
    let e = |x: f32| (techniques::srgb::encode(x.clamp(0.0, 1.0)) * 255.0).round() as u8;
    [e(c.x), e(c.y), e(c.z), 255]
}

/// The colour of direction `d` in the six-colour environment: its major axis's face's
/// (ties, which flat faces make invisible, go to x, then y).
fn six_colour(d: Vec3) -> [u8; 4] {
    let a = d.abs();
    let face = if a.x >= a.y && a.x >= a.z {
        (d.x < 0.0) as usize
    } else if a.y >= a.z {
        2 + (d.y < 0.0) as usize
    } else {
        4 + (d.z < 0.0) as usize
    };
    sky::SIX_COLOURS[face]
}

/// The unit sphere both balls are drawn from (moved and scaled by the push constants).
fn build_scene() -> Scene {
    let mut b = SceneBuilder::new("sphere_mapping (procedural)");
    let m = b.material(proc::material("mirror", None, None, 0.0));
    b.object(
        "unit ball",
        proc::sphere(1.0, 96, [1.0, 1.0], m),
        Mat4::IDENTITY,
    );
    b.scene
}

/// Shared by both backends.
struct Frame {
    scene: Scene,
    face_size: u32,
    faces: [Vec<u8>; 6],
    map_size: u32,
    map: Vec<u8>,
    linear: bool,
    yaw: f32,
    fov: f32,
}

impl Frame {
    /// The camera: headless, `--yaw` degrees around the balls, 3.4 units away and a
    /// little below their centre; in a window, the user's orbit added to it.
    fn view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let (yaw, pitch, zoom) = time
            .orbit
            .map_or((0.0, PITCH, 1.0), |o| (o.yaw, -o.pitch, o.distance / 2.5));
        orbit_view(
            self.yaw.to_radians() + yaw,
            pitch,
            DISTANCE * zoom,
            self.fov.to_radians(),
            aspect,
        )
    }

    /// The balls' push constants for `view`: the cube-mapped ball to the camera's left,
    /// the sphere-mapped one to its right (the pair turns with the camera; mirror balls
    /// look the same from every side, so this is the camera orbiting each of them).
    fn balls(view: &View) -> [EnvPush; 2] {
        let to_eye = view.eye - CENTER;
        let right = Vec3::Y.cross(to_eye).normalize_or(Vec3::X);
        let push = |side: f32, mode: u32| {
            let c = CENTER + right * (side * OFFSET);
            EnvPush {
                view: view.view.to_cols_array_2d(),
                sphere: [c.x, c.y, c.z, RADIUS],
                mode: [mode, 0, 0, 0],
            }
        };
        [push(-1.0, ENV_CUBE), push(1.0, ENV_SPHERE)]
    }

    /// The frame block: only `view_proj` and `camera_pos` are read (no lights).
    fn data(&self, view: &View) -> Result<techniques::phong::FrameData> {
        sp::frame_data(view, [0.0; 3], &[])
    }

    fn ball(&self) -> &Primitive {
        &self.scene.meshes[0].primitives[0]
    }
}

/// The Vulkan side: the sky (whose cube map the left ball reflects too), the mirrors and
/// the sphere map.
struct Vulkan<'f> {
    frame: &'f Frame,
    sky: sky::SkyPass,
    mirror: MirrorPass,
    gpu: GpuScene,
    map: Image,
    map_sampler: Sampler,
    msaa: u32,
    format: vk::Format,
}

impl<'f> Vulkan<'f> {
    fn new(ctx: &Context, format: vk::Format, msaa: u32, frame: &'f Frame) -> Result<Self> {
        let sky = sky::SkyPass::new(ctx, format, &[msaa], frame.face_size, &frame.faces)?;
        let map = engine::scene::gpu::upload_texture(
            ctx,
            "sphere map",
            frame.map_size,
            frame.map_size,
            &frame.map,
            vk::Format::R8G8B8A8_SRGB,
            1,
        )?;
        // NEAREST sphere-map sampling without mips: lavapipe's texel choice is reproduced
        // exactly by the twin (`--linear` filters it, which the twin reproduces to within
        // one step).
        let map_filter = if frame.linear {
            vk::Filter::LINEAR
        } else {
            vk::Filter::NEAREST
        };
        let map_sampler = sphere_map::sampler(ctx, "sphere map sampler", map_filter)?;
        Ok(Vulkan {
            frame,
            sky,
            mirror: MirrorPass::new(ctx, format, msaa)?,
            gpu: GpuScene::upload(ctx, &frame.scene)?,
            map,
            map_sampler,
            msaa,
            format,
        })
    }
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
        let view = f.view(extent, time);
        let block = sp::add_frame_block_pass(graph, "frame block", f.data(&view)?)?;
        let sky_push = sky::sky_push(&view, extent.width, extent.height);
        let balls = Frame::balls(&view);
        let ball = self
            .gpu
            .primitives
            .first()
            .and_then(|m| m.first())
            .copied()
            .ok_or_else(|| anyhow!("the ball mesh was not uploaded"))?;
        // One render pass: the sky first (every pixel, depth untouched), then the two
        // balls with the depth test.
        sp::add_scene_pass(
            graph,
            "sky + mirrors",
            target,
            self.format,
            extent,
            self.msaa,
            CLEAR,
            |pass| self.mirror.declare(pass, block),
            move |cmd, reads| {
                self.sky.record(cmd, self.msaa, &sky_push)?;
                let bind = MirrorBindings {
                    cube: self.sky.cube(),
                    sphere: (&self.map, &self.map_sampler),
                    gpu: &self.gpu,
                    ball,
                };
                self.mirror.record(cmd, reads, &bind, &balls)
            },
        )
    }
}

/// The software side: the same draws on the reference rasteriser with the twins.
struct Soft<'f> {
    frame: &'f Frame,
    cube: SkyCube,
    map: SphereMap,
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
        let extent = vk::Extent2D { width, height };
        let f = self.frame;
        let view = f.view(extent, time);
        let data = f.data(&view)?;
        let sky_push = sky::sky_push(&view, extent.width, extent.height);
        let balls = Frame::balls(&view);
        let ball = f.ball();
        // The clear is part of the pass, as the Vulkan pass's load operation is.
        let target = passes.time("sky + mirrors", || {
            let mut target = sp::soft_target(width, height, self.msaa, CLEAR)?;
            sky::draw_sky_soft(&mut target, sky_push, &self.cube)?;
            sphere_map::draw_mirrors_soft(&mut target, &data, &balls, ball, &self.cube, &self.map)?;
            Ok(target)
        })?;
        passes.time("resolve", || Ok(sp::resolve_srgb(&target)))
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    // The sphere map is made once, for the view rotation of the camera at `--map-yaw`
    // (any aspect: only the rotation matters).
    let made_for = orbit_view(cli.map_yaw.to_radians(), PITCH, DISTANCE, 1.0, 1.0);
    let rotation = Mat3::from_mat4(made_for.view);
    let (faces, map) = if cli.six_colours {
        (
            sky::six_colour_faces(cli.face_size),
            sphere_map::sphere_map(cli.map_size, rotation, six_colour),
        )
    } else {
        (
            sky::sky_faces(cli.face_size),
            sphere_map::sphere_map(cli.map_size, rotation, |d| srgb8(sky::sky_color(d))),
        )
    };
    if let Some(path) = &cli.write_map {
        if let Err(e) = app::save_png(path, cli.map_size, cli.map_size, &map) {
            return app::finish(Err(e.context("--write-map")), None);
        }
    }
    let frame = Frame {
        scene: build_scene(),
        face_size: cli.face_size,
        faces,
        map_size: cli.map_size,
        map,
        linear: cli.linear,
        yaw: cli.yaw,
        fov: cli.fov,
    };
    let msaa = cli.scene.msaa;
    scene_app::run(
        "sphere_mapping",
        &cli.common,
        &cli.frames,
        &cli.window,
        &cli.scene,
        |ctx: &Context, format| Vulkan::new(ctx, format, msaa, &frame),
        || {
            let texels: Vec<[u8; 4]> = frame
                .map
                .chunks_exact(4)
                .map(|p| [p[0], p[1], p[2], p[3]])
                .collect();
            let filter = if frame.linear {
                reference::Filter::Linear
            } else {
                reference::Filter::Nearest
            };
            Ok(Soft {
                frame: &frame,
                cube: SkyCube {
                    size: frame.face_size,
                    faces: frame.faces.clone(),
                },
                map: SphereMap {
                    raw: reference::Texture2D::from_rgba8(frame.map_size, frame.map_size, &texels)?,
                    sampler: reference::Sampler {
                        mag: filter,
                        min: filter,
                        mipmap: reference::Filter::Nearest,
                        wrap_u: reference::Wrap::ClampToEdge,
                        wrap_v: reference::Wrap::ClampToEdge,
                    },
                },
                msaa,
            })
        },
    )
}
