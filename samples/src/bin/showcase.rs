//! `showcase`: every technique in one render graph, one frame. A brick courtyard under a
//! procedural sky, lit by a spot light with a 2D shadow map and a point light with a cube
//! shadow map; a mirror sphere reflecting a cube map captured from its centre every frame
//! (six passes, with the sky and the shadows); a security camera rendering into a texture
//! shown on a monitor; all drawn with the normal-mapped Phong pass at 4x MSAA and
//! resolved. See samples/showcase/README.md.
//!
//! The frame's passes, in the order the graph runs them: the spot light's shadow map, the
//! point light's six cube faces, the security camera's view, the six environment faces,
//! then sky + Phong into the multisampled target, resolved at the end of that pass.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use app::window::WindowArgs;
use app::{CommonArgs, InputError};
use clap::Parser;
use engine::commands::RenderCommands;
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3};
use engine::graph::{ImageDesc, ImageHandle};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{DrawItem, LightKind, Material, SamplerDesc, Scene};
use engine::{vk, Context};
use reference::shadow::ShadowSampler;
use std::path::PathBuf;
use std::process::ExitCode;
use techniques::cube_capture::{self, CubeCapture};
use techniques::phong::fx::{DepthCube, Fx, FxData};
use techniques::phong::{
    self as sp, Effects, LiveTexture, PhongInputs, PhongPass, PhongReads, SceneLight,
    ScenePassTarget, SoftScene, Surface, View, VkFx, VkScene, COLOR_FORMAT,
};
use techniques::render_to_texture;
use techniques::shadow::{self, Bias, ShadowBlock, ShadowDraws, ShadowPipeline};
use techniques::sky::twin::SkyCube;
use techniques::sky::{self, SkyPass};

/// Every technique in one frame.
#[derive(Parser, Debug)]
#[command(
    about = "Renders the showcase: shadows (spot and point), a dynamic cube-map reflection, a sky box, a security-camera monitor, normal mapping and 4x MSAA in one render graph; writes a PNG"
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
    /// Texels along the spot light's shadow map.
    #[arg(long, default_value_t = 2048, value_parser = clap::value_parser!(u32).range(16..=8192))]
    shadow_size: u32,
    /// Texels along each face of the point light's cube shadow map.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(16..=4096))]
    cube_shadow_size: u32,
    /// Texels along each face of the mirror's environment map.
    #[arg(long, default_value_t = 128, value_parser = clap::value_parser!(u32).range(8..=2048))]
    env_size: u32,
    /// A glTF model to stand in the courtyard.
    #[arg(long)]
    model: Option<PathBuf>,
}

const CLEAR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];
const AMBIENT: [f32; 3] = [0.06, 0.065, 0.08];
/// The mirror sphere's centre: the environment map's viewpoint.
const MIRROR: Vec3 = Vec3::new(0.2, 0.75, 0.4);
/// The point light (a lamp on the right).
const LAMP: Vec3 = Vec3::new(2.2, 1.9, 0.6);
/// The security camera's image.
const FEED: (u32, u32) = (320, 180);
const SKY_SIZE: u32 = 256;
const SPOT_BIAS: Bias = Bias {
    constant: 1.25,
    slope: 1.75,
};
const CUBE_BIAS: Bias = Bias {
    constant: 2.0,
    slope: 2.0,
};
/// Near and far of the point light's cube faces.
const CUBE_RANGE: (f32, f32) = (0.05, 12.0);

/// Which draws each pass makes.
struct Draws {
    /// Everything: the shadow casters and the main camera's draws.
    all: Vec<DrawItem>,
    /// All but the mirror (the environment faces).
    around_mirror: Vec<DrawItem>,
    /// All but the monitor (the security camera cannot film its own screen).
    camera: Vec<DrawItem>,
}

/// What both backends share.
struct Frame {
    scene: Scene,
    /// The mirror's reflectivity, by material.
    surfaces: Vec<Surface>,
    draws: Draws,
    lights: Vec<SceneLight>,
    spot_matrix: Mat4,
    screen_material: usize,
    sky: SkyCube,
    shadow_size: u32,
    cube_size: u32,
    env_size: u32,
}

/// The courtyard: a tiled floor, three normal-mapped brick walls, a crate, a pillar, a
/// ball, the mirror sphere and the monitor (or a glTF model in place of the crate).
fn build_scene(model: Option<Scene>) -> (Scene, [usize; 3], usize, Vec<Surface>) {
    let mut b = SceneBuilder::new("showcase (procedural)");
    let sampler = SamplerDesc::default();
    let tiles = b.texture(
        proc::checker("tiles", 128, 8, [205, 200, 190, 255], [95, 88, 80, 255]),
        sampler,
    );
    let bricks = b.texture(proc::brick_normal_map(), sampler);
    let bumps = b.texture(proc::bump_normal_map(), sampler);
    let floor = b.material(proc::material("floor", Some(tiles), None, 0.7));
    let wall = b.material(Material {
        base_color_factor: [0.62, 0.3, 0.22, 1.0],
        double_sided: true,
        ..proc::material("bricks", None, Some(bricks), 0.6)
    });
    let half_pi = std::f32::consts::FRAC_PI_2;
    b.object(
        "floor",
        proc::quad(8.0, 8.0, [4.0, 4.0], floor),
        Mat4::from_rotation_x(-half_pi),
    );
    for (name, at) in [
        (
            "back wall",
            Mat4::from_translation(Vec3::new(0.0, 1.5, -4.0)),
        ),
        (
            "left wall",
            Mat4::from_translation(Vec3::new(-4.0, 1.5, 0.0)) * Mat4::from_rotation_y(half_pi),
        ),
        (
            "right wall",
            Mat4::from_translation(Vec3::new(4.0, 1.5, 0.0)) * Mat4::from_rotation_y(-half_pi),
        ),
    ] {
        b.object(name, proc::quad(8.0, 3.0, [4.0, 1.5], wall), at);
    }
    let gold = b.material(Material {
        base_color_factor: [0.85, 0.65, 0.25, 1.0],
        ..proc::material("crate", None, Some(bumps), 0.5)
    });
    let stone = b.material(Material {
        base_color_factor: [0.75, 0.75, 0.72, 1.0],
        ..proc::material("stone", None, None, 0.7)
    });
    let teal = b.material(Material {
        base_color_factor: [0.1, 0.55, 0.6, 1.0],
        ..proc::material("teal", None, Some(bumps), 0.3)
    });
    match model {
        Some(m) => {
            let fit = proc::stand_on_floor(&m.bounds(), 1.5);
            b.add_model(m, Mat4::from_translation(Vec3::new(-1.5, 0.0, 0.2)) * fit);
        }
        None => {
            b.object(
                "crate",
                proc::cuboid(Vec3::splat(0.8), [1.0, 1.0], gold),
                Mat4::from_translation(Vec3::new(-1.5, 0.4, 0.2)) * Mat4::from_rotation_y(0.5),
            );
        }
    }
    b.object(
        "pillar",
        proc::cuboid(Vec3::new(0.35, 2.2, 0.35), [1.0, 2.0], stone),
        Mat4::from_translation(Vec3::new(1.4, 1.1, -1.6)),
    );
    b.object(
        "ball",
        proc::sphere(0.3, 32, [2.0, 1.0], teal),
        Mat4::from_translation(Vec3::new(1.6, 0.3, 1.3)),
    );
    let mirror_material = b.material(Material {
        base_color_factor: [0.9, 0.9, 0.95, 1.0],
        ..proc::material("mirror", None, None, 0.15)
    });
    let mirror = b.object(
        "mirror",
        proc::sphere(0.55, 64, [1.0, 1.0], mirror_material),
        Mat4::from_translation(MIRROR),
    );
    // The monitor on the left wall: a bezel and an unlit screen whose base colour is the
    // camera's image, bound per frame in place of its "no signal" pattern.
    let bezel = b.material(Material {
        base_color_factor: [0.02, 0.02, 0.02, 1.0],
        ..proc::material("bezel", None, None, 0.3)
    });
    let no_signal = b.texture(
        proc::checker("no signal", 16, 4, [20, 30, 60, 255], [40, 50, 90, 255]),
        render_to_texture::FEED_SAMPLER,
    );
    let screen = b.material(Material {
        unlit: true,
        ..proc::material("screen", Some(no_signal), None, 1.0)
    });
    let at = Mat4::from_translation(Vec3::new(-3.98, 1.6, -1.2)) * Mat4::from_rotation_y(half_pi);
    let bezel_mesh = b.object("bezel", proc::quad(1.7, 1.0, [1.0, 1.0], bezel), at);
    let monitor = b.object(
        "monitor",
        proc::quad(1.6, 0.9, [1.0, 1.0], screen),
        at * Mat4::from_translation(Vec3::new(0.0, 0.0, 0.01)),
    );
    let mut surfaces = vec![Surface::default(); mirror_material + 1];
    surfaces[mirror_material].reflectivity = 0.85;
    (b.scene, [mirror, monitor, bezel_mesh], screen, surfaces)
}

impl Frame {
    fn new(cli: &Cli) -> Result<Frame> {
        let model = match &cli.model {
            Some(path) => Some(engine::scene::load(path).map_err(|e| InputError(e.to_string()))?),
            None => None,
        };
        let (scene, [mirror, monitor, bezel], screen_material, surfaces) = build_scene(model);
        let all = scene.draw_items();
        let draws = Draws {
            around_mirror: all.iter().filter(|d| d.mesh != mirror).cloned().collect(),
            camera: all
                .iter()
                .filter(|d| d.mesh != monitor && d.mesh != bezel)
                .cloned()
                .collect(),
            all,
        };
        let spot = SceneLight::aimed(
            "spot",
            LightKind::Spot {
                inner_cone: 0.45,
                outer_cone: 0.6,
            },
            [1.0, 0.93, 0.8],
            28.0,
            Vec3::new(-1.8, 4.2, 2.6),
            Vec3::new(0.0, 0.0, -0.6),
        );
        let lamp = SceneLight::new(
            "lamp",
            LightKind::Point,
            [1.0, 0.6, 0.3],
            3.0,
            Mat4::from_translation(LAMP),
        );
        let sky_fill = SceneLight::aimed(
            "sky",
            LightKind::Directional,
            [0.45, 0.55, 0.8],
            0.25,
            Vec3::new(0.5, 1.0, 0.8),
            Vec3::ZERO,
        );
        let spot_matrix = shadow::light_matrix(&spot, &scene.bounds())?;
        Ok(Frame {
            scene,
            surfaces,
            draws,
            lights: vec![spot, lamp, sky_fill],
            spot_matrix,
            screen_material,
            sky: SkyCube {
                size: SKY_SIZE,
                faces: sky::sky_faces(SKY_SIZE),
            },
            shadow_size: cli.shadow_size,
            cube_size: cli.cube_shadow_size,
            env_size: cli.env_size,
        })
    }

    fn main_view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let (yaw, pitch, zoom) = time
            .orbit
            .map_or((0.35, 0.28, 1.0), |o| (o.yaw, o.pitch, o.distance / 2.5));
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        let target = Vec3::new(-0.3, 0.9, -0.6);
        View::look_at(
            target + dir * 6.0 * zoom,
            target,
            55f32.to_radians(),
            aspect,
            0.1,
            60.0,
        )
    }

    /// The security camera: high in the right corner, looking across the courtyard.
    fn camera_view(&self) -> View {
        View::look_at(
            Vec3::new(3.6, 2.8, -3.6),
            Vec3::new(-0.6, 0.5, 0.6),
            60f32.to_radians(),
            FEED.0 as f32 / FEED.1 as f32,
            0.1,
            60.0,
        )
    }

    /// The environment map: `env_size`² faces seen from the mirror's centre.
    fn capture(&self, format: vk::Format) -> CubeCapture {
        CubeCapture {
            format,
            clear: CLEAR,
            ..CubeCapture::new(self.env_size, MIRROR)
        }
    }

    fn shadows(&self) -> ShadowBlock {
        ShadowBlock {
            map_2d: Some((0, self.spot_matrix, self.shadow_size, 1)),
            cube: Some((1, CUBE_RANGE.0, CUBE_RANGE.1)),
        }
    }

    fn fx_data(&self) -> FxData {
        self.shadows().fx_data()
    }
}

struct Vulkan<'f> {
    frame: &'f Frame,
    shadow: ShadowPipeline,
    spot_sampler: Sampler,
    cube_sampler: Sampler,
    env_sampler: Sampler,
    screen_sampler: Sampler,
    sky: SkyPass,
    /// The environment faces (mirrored: clockwise fronts), 1x, with shadows.
    capture: PhongPass,
    /// The security camera, 1x, with shadows.
    camera: PhongPass,
    /// The main pass: shadows and reflections.
    main: PhongPass,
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
        let f = self.frame;
        let fx_block = sp::add_block_pass(graph, "effects block", f.fx_data())?;
        // Shadows: the spot light's 2D map and the point light's six cube faces.
        let casters = |bias| ShadowDraws {
            pipeline: &self.shadow,
            gpu: &self.gpu,
            scene: &f.scene,
            items: &f.draws.all,
            bias,
        };
        let map = graph.create_image(
            "spot shadow",
            ImageDesc::new(shadow::SHADOW_FORMAT, f.shadow_size, f.shadow_size),
        );
        let map = shadow::add_shadow_pass(
            graph,
            "spot shadow",
            map,
            None,
            f.spot_matrix,
            casters(SPOT_BIAS),
        )?;
        let (near, far) = CUBE_RANGE;
        let cube = shadow::add_cube_shadow_passes(
            graph,
            "point shadow",
            f.cube_size,
            LAMP,
            near,
            far,
            casters(CUBE_BIAS),
        )?;
        let shadows = VkFx {
            block: fx_block,
            shadow_map: Some((map, &self.spot_sampler)),
            shadow_cube: Some((cube, &self.cube_sampler)),
            env: None,
            light_map: None,
        };
        // The security camera's view, into a texture.
        let camera_block = sp::add_frame_block_pass(
            graph,
            "camera block",
            sp::frame_data(&f.camera_view(), AMBIENT, &f.lights)?,
        )?;
        let (fw, fh) = FEED;
        let feed = graph.create_image("camera feed", ImageDesc::new(self.format, fw, fh));
        let camera_push = sky::sky_push(&f.camera_view(), fw, fh);
        let at = ScenePassTarget {
            image: feed,
            layer: None,
            format: self.format,
            extent: vk::Extent2D {
                width: fw,
                height: fh,
            },
            samples: 1,
            depth_format: techniques::phong::DEPTH_FORMAT,
        };
        let feed = sp::add_scene_pass_at(
            graph,
            "security camera",
            at,
            CLEAR,
            |pass| {
                let inputs = PhongInputs {
                    fx: Some(shadows),
                    ..PhongInputs::new(camera_block)
                };
                self.camera.declare(pass, &inputs)
            },
            move |cmd, reads| {
                self.sky.record(cmd, 1, &camera_push)?;
                let items = &f.draws.camera;
                sp::record_scene(cmd, &self.camera, &self.gpu, &f.scene, &reads, items, 1)
            },
        )?;
        let live = LiveTexture {
            material: f.screen_material,
            image: feed,
            sampler: &self.screen_sampler,
        };
        // The environment map: six faces from the mirror's centre, sky and shadows
        // included, the mirror left out.
        let env = f.capture(self.format).add_passes(
            graph,
            |view| sp::frame_data(view, AMBIENT, &f.lights),
            |pass, block| {
                let inputs = PhongInputs {
                    fx: Some(shadows),
                    live: Some(live),
                    ..PhongInputs::new(block)
                };
                self.capture.declare(pass, &inputs)
            },
            move |face| {
                let push = sky::face_sky_push(face, f.env_size);
                move |cmd: &mut RenderCommands<'_>, reads: PhongReads<'a>| {
                    self.sky.record(cmd, 1, &push)?;
                    let items = &f.draws.around_mirror;
                    sp::record_scene(cmd, &self.capture, &self.gpu, &f.scene, &reads, items, 1)
                }
            },
        )?;
        // The main pass: sky, then everything with shadows and reflections, 4x, resolved.
        let view = f.main_view(extent, time);
        let block = sp::add_frame_block_pass(
            graph,
            "frame block",
            sp::frame_data(&view, AMBIENT, &f.lights)?,
        )?;
        let push = sky::sky_push(&view, extent.width, extent.height);
        let at = ScenePassTarget {
            image: target,
            layer: None,
            format: self.format,
            extent,
            samples: self.msaa,
            depth_format: techniques::phong::DEPTH_FORMAT,
        };
        let all = VkFx {
            env: Some((env, &self.env_sampler)),
            ..shadows
        };
        sp::add_scene_pass_at(
            graph,
            "sky + phong",
            at,
            CLEAR,
            |pass| {
                let inputs = PhongInputs {
                    fx: Some(all),
                    live: Some(live),
                    ..PhongInputs::new(block)
                };
                self.main.declare(pass, &inputs)
            },
            move |cmd, reads| {
                self.sky.record(cmd, self.msaa, &push)?;
                let (items, msaa) = (&f.draws.all, self.msaa);
                sp::record_scene(cmd, &self.main, &self.gpu, &f.scene, &reads, items, msaa)
            },
        )
    }
}

struct Soft<'f> {
    frame: &'f Frame,
    soft: SoftScene,
    msaa: u32,
}

impl Soft<'_> {
    /// One scene pass on the reference: the sky, then `items` with `fx`.
    #[allow(clippy::too_many_arguments)]
    fn scene_pass(
        &self,
        (width, height, samples): (u32, u32, u32),
        view: &View,
        items: &[DrawItem],
        fx: &Fx<'_>,
        live: Option<(usize, techniques::phong::twin::BoundTexture<'_>)>,
        sky_push: techniques::sky::twin::SkyPush,
        front: reference::FrontFace,
    ) -> Result<reference::Target> {
        let f = self.frame;
        let data = sp::frame_data(view, AMBIENT, &f.lights)?;
        let mut t = sp::soft_target(width, height, samples, CLEAR)?;
        sky::draw_sky_soft(&mut t, sky_push, &f.sky)?;
        sp::draw_scene_soft_fx(
            &mut t, &f.scene, &self.soft, &data, items, true, live, fx, front,
        )?;
        Ok(t)
    }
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
        let map = passes.time("spot shadow", || {
            shadow::render_shadow_soft(
                &f.scene,
                &f.draws.all,
                f.spot_matrix,
                f.shadow_size,
                SPOT_BIAS,
            )
        })?;
        let (near, far) = CUBE_RANGE;
        let cube: DepthCube = passes.time("point shadow", || {
            shadow::render_cube_shadow_soft(
                &f.scene,
                &f.draws.all,
                f.cube_size,
                LAMP,
                near,
                far,
                CUBE_BIAS,
            )
        })?;
        let shadows = Fx {
            data: f.fx_data(),
            shadow_map: Some((&map, ShadowSampler::default())),
            shadow_cube: Some(&cube),
            ..Fx::NONE
        };
        let (fw, fh) = FEED;
        let feed = passes.time("security camera", || {
            let view = f.camera_view();
            let t = self.scene_pass(
                (fw, fh, 1),
                &view,
                &f.draws.camera,
                &shadows,
                None,
                sky::sky_push(&view, fw, fh),
                reference::FrontFace::CounterClockwise,
            )?;
            render_to_texture::soft_feed(&t)
        })?;
        let live = Some((f.screen_material, feed.bound()));
        let env = f.capture(COLOR_FORMAT).render_soft(|face, name, view| {
            passes.time(&format!("env {name}"), || {
                let t = self.scene_pass(
                    (f.env_size, f.env_size, 1),
                    view,
                    &f.draws.around_mirror,
                    &shadows,
                    live,
                    sky::face_sky_push(face, f.env_size),
                    reference::FrontFace::Clockwise,
                )?;
                Ok(t.resolve().into_iter().flatten().collect())
            })
        })?;
        let all = Fx {
            env: Some(&env),
            ..shadows
        };
        let view = f.main_view(vk::Extent2D { width, height }, time);
        let target = passes.time("sky + phong", || {
            self.scene_pass(
                (width, height, self.msaa),
                &view,
                &f.draws.all,
                &all,
                live,
                sky::sky_push(&view, width, height),
                reference::FrontFace::CounterClockwise,
            )
        })?;
        passes.time("resolve", || Ok(sp::resolve_srgb(&target)))
    }
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let frame = match Frame::new(&cli) {
        Ok(f) => f,
        Err(e) => return app::finish(Err(e), None),
    };
    let msaa = cli.scene.msaa;
    scene_app::run(
        "showcase",
        &cli.common,
        &cli.frames,
        &cli.window,
        &cli.scene,
        |ctx: &Context, format| {
            let shadows = Effects {
                shadow_2d: true,
                shadow_cube: true,
                ..Effects::NONE
            };
            let everything = Effects {
                env: true,
                ..shadows
            };
            let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
            Ok(Vulkan {
                frame: &frame,
                shadow: ShadowPipeline::new(ctx)?,
                spot_sampler: shadow::shadow_sampler(ctx, "spot shadow sampler", true)?,
                cube_sampler: shadow::shadow_sampler(ctx, "cube shadow sampler", false)?,
                env_sampler: cube_capture::env_sampler(ctx)?,
                screen_sampler: render_to_texture::feed_sampler(ctx)?,
                sky: SkyPass::new(ctx, format, &[1, msaa], SKY_SIZE, &frame.sky.faces)?,
                capture: cube_capture::phong_pass(ctx, format, shadows)?,
                camera: PhongPass::with_effects(ctx, format, &[1], shadows, ccw)?,
                main: PhongPass::with_effects(ctx, format, &[msaa], everything, ccw)?,
                gpu: VkScene::upload_with(ctx, &frame.scene, true, &frame.surfaces)?,
                format,
                msaa,
            })
        },
        || {
            Ok(Soft {
                frame: &frame,
                soft: SoftScene::with_surfaces(&frame.scene, &frame.surfaces)?,
                msaa,
            })
        },
    )
}
