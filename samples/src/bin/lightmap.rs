//! `lightmap`: baked against dynamic lighting, side by side. A small courtyard (a floor,
//! two walls, three boxes) lit by one spot light is drawn twice with the same camera:
//! the left half with its direct light (shadows included) baked into a light-map atlas
//! by the `lightmap` crate (one texture read per pixel, the `FX_LIGHTMAP` variant of
//! `phong.frag`), the right half lit per pixel with a 2D shadow map (`FX_SHADOW_2D`). The bake is cached on
//! disk. See samples/lightmap/README.md.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::scene_app::{self, FrameTime, PassTimes, SceneArgs, SoftFrame, VkFrame};
use app::window::WindowArgs;
use app::{CommonArgs, InputError};
use clap::{Parser, ValueEnum};
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3};
use engine::graph::{ImageDesc, ImageHandle};
use engine::resources::Image;
use engine::scene::gpu::TextureUse;
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{DrawItem, Filter, LightKind, Material, SamplerDesc, Scene, Wrap};
use engine::{vk, Context};
use lightmap::{self, BakeSettings, CacheOutcome};
use reference::shadow::ShadowSampler;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use techniques::phong::fx::FxData;
use techniques::phong::{
    self as sp, Effects, PhongPass, SceneLight, SoftScene, SoftTexture, Surface, View, VkScene,
};
use techniques::shadow::{self, Bias, ShadowBlock, ShadowDraws, ShadowPipeline};

/// Light maps: baked direct light and shadows next to the same light computed per frame.
#[derive(Parser, Debug)]
#[command(
    about = "Draws a courtyard lit by a baked light map (left) and by dynamic lighting with a shadow map (right) and writes a PNG"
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
    /// What the image shows: the baked half left and the dynamic half right (split), or
    /// the whole view baked or dynamic.
    #[arg(long, value_enum, default_value_t = Mode::Split)]
    mode: Mode,
    /// Leave out the labels ("baked", "dynamic") at the top of each half of the split.
    #[arg(long)]
    no_labels: bool,
    /// Width and height of the square light-map atlas in texels.
    #[arg(long, value_name = "N", default_value_t = 512, value_parser = clap::value_parser!(u32).range(16..=8192))]
    bake_size: u32,
    /// Light-map texels per world unit (the bake's resolution on every surface).
    #[arg(long, value_name = "T", default_value_t = 32.0, value_parser = parse_density)]
    texels_per_unit: f32,
    /// Where baked light maps are cached (default: $XDG_CACHE_HOME/vkengine/lightmaps,
    /// else ~/.cache/vkengine/lightmaps).
    #[arg(long, value_name = "PATH", conflicts_with = "no_cache")]
    cache_dir: Option<PathBuf>,
    /// Bake every run; read and write no cache.
    #[arg(long)]
    no_cache: bool,
    /// A glTF model to stand in the courtyard instead of the boxes (static: it is baked
    /// too, with one light-map chart per plane, so curved models may need a larger
    /// --bake-size).
    #[arg(long, value_name = "PATH")]
    model: Option<PathBuf>,
    /// The dynamic half without its shadow map (the test uses it to find shadow edges).
    #[arg(long, hide = true)]
    no_shadows: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    Split,
    Baked,
    Dynamic,
}

fn parse_density(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t.is_finite() && t > 0.0 && t <= 1024.0 => Ok(t),
        _ => Err(format!("'{s}' is not a texel density in (0, 1024]")),
    }
}

const CLEAR: [f32; 4] = [0.015, 0.017, 0.022, 0.0];
/// The dynamic half's shadow map: texels along its side, PCF radius (3 x 3), bias.
const SHADOW_SIZE: u32 = 2048;
const PCF_RADIUS: u32 = 1;
const BIAS: Bias = Bias {
    constant: 1.25,
    slope: 1.75,
};

/// What both backends share.
struct Frame {
    /// The unwrapped scene (`uv1` = atlas coordinates) with its own materials: the
    /// dynamic half.
    dynamic: Scene,
    /// The same geometry with a material on every primitive: the baked half.
    baked: Scene,
    /// Every material of `baked` light-mapped.
    baked_surfaces: Vec<Surface>,
    items: Vec<DrawItem>,
    lights: Vec<SceneLight>,
    ambient: [f32; 3],
    /// Clip from world of the spot light's shadow map.
    light_matrix: Mat4,
    /// The light map: side, linear RGBA8 texels (light / scale), scale.
    map_size: u32,
    map_rgba: Vec<u8>,
    map_scale: f32,
    mode: Mode,
    shadows: bool,
}

/// The courtyard: a floor, a back and a left wall, three boxes (or `model`). Every
/// material is rough and non-metallic (roughness 1: specular 0.002, which the bake
/// leaves out).
fn build_scene(model: Option<Scene>) -> Scene {
    let mut b = SceneBuilder::new("lightmap courtyard (procedural)");
    let tiles = b.texture(
        proc::checker("tiles", 64, 8, [200, 198, 190, 255], [150, 146, 140, 255]),
        SamplerDesc::default(),
    );
    let floor = b.material(proc::material("floor", Some(tiles), None, 1.0));
    let wall = b.material(Material {
        base_color_factor: [0.78, 0.74, 0.66, 1.0],
        ..proc::material("wall", None, None, 1.0)
    });
    let half_pi = std::f32::consts::FRAC_PI_2;
    b.object(
        "floor",
        proc::quad(8.0, 8.0, [4.0, 4.0], floor),
        Mat4::from_rotation_x(-half_pi),
    );
    b.object(
        "back wall",
        proc::quad(8.0, 3.0, [1.0, 1.0], wall),
        Mat4::from_translation(Vec3::new(0.0, 1.5, -4.0)),
    );
    b.object(
        "left wall",
        proc::quad(8.0, 3.0, [1.0, 1.0], wall),
        Mat4::from_translation(Vec3::new(-4.0, 1.5, 0.0)) * Mat4::from_rotation_y(half_pi),
    );
    match model {
        Some(m) => {
            let fit = proc::stand_on_floor(&m.bounds(), 1.6);
            b.add_model(m, fit);
        }
        None => {
            let colour = |b: &mut SceneBuilder, name: &str, c: [f32; 3]| {
                b.material(Material {
                    base_color_factor: [c[0], c[1], c[2], 1.0],
                    ..proc::material(name, None, None, 1.0)
                })
            };
            let red = colour(&mut b, "red", [0.72, 0.2, 0.14]);
            let blue = colour(&mut b, "blue", [0.2, 0.34, 0.75]);
            let white = colour(&mut b, "white", [0.8, 0.8, 0.8]);
            b.object(
                "crate",
                proc::cuboid(Vec3::splat(1.0), [1.0, 1.0], red),
                Mat4::from_translation(Vec3::new(-1.2, 0.5, -1.0)) * Mat4::from_rotation_y(0.5),
            );
            b.object(
                "pillar",
                proc::cuboid(Vec3::new(0.6, 2.2, 0.6), [1.0, 1.0], blue),
                Mat4::from_translation(Vec3::new(1.0, 1.1, -2.2)),
            );
            b.object(
                "step",
                proc::cuboid(Vec3::new(1.2, 0.4, 0.8), [1.0, 1.0], white),
                Mat4::from_translation(Vec3::new(0.6, 0.2, 0.9)) * Mat4::from_rotation_y(-0.3),
            );
        }
    }
    b.scene
}

/// `scene` with every material light-mapped (the surfaces, by material); primitives
/// without a material get a copy of the default one, as the default material's surface
/// is not light-mapped.
fn light_mapped(scene: &Scene) -> (Scene, Vec<Surface>) {
    let mut s = scene.clone();
    let default = s.materials.len();
    let mut used_default = false;
    for mesh in &mut s.meshes {
        for p in &mut mesh.primitives {
            if p.material.is_none_or(|m| m >= default) {
                p.material = Some(default);
                used_default = true;
            }
        }
    }
    if used_default {
        s.materials.push(Material::default());
    }
    let surface = Surface {
        light_mapped: true,
        ..Surface::default()
    };
    let surfaces = vec![surface; s.materials.len()];
    (s, surfaces)
}

impl Frame {
    fn new(cli: &Cli) -> Result<Frame> {
        let model = match &cli.model {
            Some(path) => Some(engine::scene::load(path).map_err(|e| InputError(e.to_string()))?),
            None => None,
        };
        let scene = build_scene(model);
        let spot = LightKind::Spot {
            inner_cone: 0.55,
            outer_cone: 0.78,
        };
        let key = SceneLight::aimed(
            "spot",
            spot,
            [1.0, 0.93, 0.82],
            34.0,
            Vec3::new(3.6, 4.4, -0.2),
            Vec3::new(-1.4, 0.0, -1.2),
        );
        let lights = vec![key];
        let ambient = [0.06, 0.065, 0.08];

        let settings = BakeSettings {
            texels_per_unit: cli.texels_per_unit,
            atlas_size: cli.bake_size,
            ..BakeSettings::default()
        };
        let cache_dir = if cli.no_cache {
            None
        } else {
            cli.cache_dir.clone().or_else(lightmap::default_cache_dir)
        };
        let statics: Vec<usize> = (0..scene.draw_items().len()).collect();
        let t0 = Instant::now();
        let unwrapped = lightmap::unwrap(&scene, &statics, &settings)
            .map_err(|e| InputError(format!("{e:#}")))?;
        let unwrap_ms = t0.elapsed().as_secs_f64() * 1e3;
        let t1 = Instant::now();
        let (map, outcome) = lightmap::bake(
            &unwrapped.scene,
            &statics,
            &lights,
            &settings,
            cache_dir.as_deref(),
        )?;
        let secs = t1.elapsed().as_secs_f64();
        let file = cache_dir
            .as_deref()
            .map(|d| lightmap::cache_path(d, &map.key).display().to_string());
        let what = format!(
            "light map: {0} x {0} texels, {1} charts (unwrapped in {unwrap_ms:.1} ms)",
            map.size,
            unwrapped.charts.len()
        );
        match (&outcome, &file) {
            (CacheOutcome::Loaded, Some(f)) => {
                println!("{what}, loaded from the cache in {:.1} ms ({f})", secs * 1e3)
            }
            (CacheOutcome::Baked, Some(f)) => {
                println!("{what}, baked in {secs:.3} s, written to the cache ({f})")
            }
            (CacheOutcome::Rebaked(why), Some(f)) => println!(
                "{what}, baked in {secs:.3} s (the cached file was unusable: {why}), written to the cache ({f})"
            ),
            _ => println!("{what}, baked in {secs:.3} s (no cache)"),
        }
        let map_scale = map.max_value();
        let light_matrix = shadow::light_matrix(&lights[0], &unwrapped.scene.bounds())?;
        let dynamic = unwrapped.scene;
        let (baked, baked_surfaces) = light_mapped(&dynamic);
        Ok(Frame {
            items: dynamic.draw_items(),
            baked,
            baked_surfaces,
            dynamic,
            lights,
            ambient,
            light_matrix,
            map_size: map.size,
            map_rgba: map.to_rgba8(map_scale),
            map_scale,
            mode: cli.mode,
            shadows: !cli.no_shadows,
        })
    }

    fn view(&self, extent: vk::Extent2D, time: FrameTime) -> View {
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let (yaw, pitch, zoom) = time
            .orbit
            .map_or((0.72, 0.5, 1.0), |o| (o.yaw, o.pitch, o.distance / 2.5));
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        let target = Vec3::new(-0.5, 0.5, -0.8);
        View::look_at(
            target + dir * 7.4 * zoom,
            target,
            45f32.to_radians(),
            aspect,
            0.1,
            60.0,
        )
    }

    /// The effects block of both halves: the shadow map (light 0, unless the dynamic
    /// half goes without) and the light map's scale.
    fn fx_data(&self) -> FxData {
        let block = ShadowBlock {
            map_2d: Some((0, self.light_matrix, SHADOW_SIZE, PCF_RADIUS)),
            cube: None,
        };
        let mut d = block.fx_data();
        if !self.shadows {
            d.lights[0] = -1;
        }
        d.lightmap[0] = self.map_scale;
        d
    }

    /// Split mode: the baked half is the columns left of `width / 2`, the dynamic half
    /// the rest. They meet without a gap: at 4x lavapipe's scissor test lets some
    /// samples of the column left of a scissor rectangle pass (Mesa 22.3: a clear
    /// divider column came out half covered; the specification tests whole pixels), and
    /// the dynamic half, drawn second at the same depths, fails the `LESS` depth test
    /// on every sample the baked half has drawn, so the stray samples change nothing.
    fn split_column(width: u32) -> u32 {
        width / 2
    }

    fn draws_baked(&self) -> bool {
        self.mode != Mode::Dynamic
    }

    fn draws_dynamic(&self) -> bool {
        self.mode != Mode::Baked
    }
}

/// Linear, no mips, clamp to edge: the light map's sampler on both backends.
fn light_map_sampler() -> SamplerDesc {
    SamplerDesc {
        mag: Filter::Linear,
        min: Filter::Linear,
        mipmap: None,
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
    }
}

struct Vulkan<'f> {
    frame: &'f Frame,
    shadow: ShadowPipeline,
    shadow_sampler: Sampler,
    baked_pass: PhongPass,
    dynamic_pass: PhongPass,
    baked_gpu: VkScene,
    dynamic_gpu: VkScene,
    light_map: Image,
    light_map_sampler: Sampler,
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
        let view = f.view(extent, time);
        let block = sp::add_frame_block_pass(
            graph,
            "frame block",
            sp::frame_data(&view, f.ambient, &f.lights)?,
        )?;
        let fx_block = sp::add_block_pass(graph, "effects block", f.fx_data())?;
        let map = if f.draws_dynamic() {
            let map = graph.create_image(
                "shadow map",
                ImageDesc::new(shadow::SHADOW_FORMAT, SHADOW_SIZE, SHADOW_SIZE),
            );
            let draws = ShadowDraws {
                pipeline: &self.shadow,
                gpu: &self.dynamic_gpu,
                scene: &f.dynamic,
                items: &f.items,
                bias: BIAS,
            };
            Some(shadow::add_shadow_pass(
                graph,
                "shadow map",
                map,
                None,
                f.light_matrix,
                draws,
            )?)
        } else {
            None
        };
        let at = sp::ScenePassTarget {
            image: target,
            layer: None,
            format: self.format,
            extent,
            samples: self.msaa,
            depth_format: sp::DEPTH_FORMAT,
        };
        let fx = sp::VkFx {
            block: fx_block,
            shadow_map: None,
            shadow_cube: None,
            env: None,
            light_map: None,
        };
        let split = f.mode == Mode::Split;
        let mid = Frame::split_column(extent.width);
        let draw_baked = f.draws_baked() && (!split || mid > 0);
        let dynamic_map = map.filter(|_| !split || mid < extent.width);
        sp::add_scene_pass_at(
            graph,
            "baked | dynamic",
            at,
            CLEAR,
            |pass| {
                // Each half declares what its variant reads: the light map, or the shadow.
                let baked = sp::VkFx {
                    light_map: Some((&self.light_map, &self.light_map_sampler)),
                    ..fx
                };
                let baked = draw_baked
                    .then(|| {
                        let inputs = sp::PhongInputs {
                            fx: Some(baked),
                            ..sp::PhongInputs::new(block)
                        };
                        self.baked_pass.declare(pass, &inputs)
                    })
                    .transpose()?;
                let dynamic = dynamic_map
                    .map(|m| {
                        let inputs = sp::PhongInputs {
                            fx: Some(sp::VkFx {
                                shadow_map: Some((m, &self.shadow_sampler)),
                                ..fx
                            }),
                            ..sp::PhongInputs::new(block)
                        };
                        self.dynamic_pass.declare(pass, &inputs)
                    })
                    .transpose()?;
                Ok((baked, dynamic))
            },
            move |cmd, (baked, dynamic)| {
                let columns = |x0: u32, x1: u32| vk::Rect2D {
                    offset: vk::Offset2D { x: x0 as i32, y: 0 },
                    extent: vk::Extent2D {
                        width: x1 - x0,
                        height: extent.height,
                    },
                };
                if let Some(reads) = baked {
                    if split {
                        cmd.set_scissor(columns(0, mid));
                    }
                    let (pass, gpu) = (&self.baked_pass, &self.baked_gpu);
                    sp::record_scene(cmd, pass, gpu, &f.baked, &reads, &f.items, self.msaa)?;
                }
                if let Some(reads) = dynamic {
                    if split {
                        cmd.set_scissor(columns(mid, extent.width));
                    }
                    let (pass, gpu) = (&self.dynamic_pass, &self.dynamic_gpu);
                    sp::record_scene(cmd, pass, gpu, &f.dynamic, &reads, &f.items, self.msaa)?;
                }
                Ok(())
            },
        )
    }
}

struct Soft<'f> {
    frame: &'f Frame,
    baked: SoftScene,
    dynamic: SoftScene,
    light_map: SoftTexture,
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
        let view = f.view(vk::Extent2D { width, height }, time);
        let data = sp::frame_data(&view, f.ambient, &f.lights)?;
        let draw = |scene: &Scene,
                    soft: &SoftScene,
                    fx: &techniques::phong::fx::Fx<'_>|
         -> Result<Vec<u8>> {
            let mut target = sp::soft_target(width, height, self.msaa, CLEAR)?;
            let front = reference::FrontFace::CounterClockwise;
            sp::draw_scene_soft_fx(
                &mut target,
                scene,
                soft,
                &data,
                &f.items,
                true,
                None,
                fx,
                front,
            )?;
            Ok(sp::resolve_srgb(&target))
        };
        let baked = if f.draws_baked() {
            let fx = techniques::phong::fx::Fx {
                data: f.fx_data(),
                light_map: Some(self.light_map.bound()),
                ..techniques::phong::fx::Fx::NONE
            };
            Some(passes.time("phong + light map", || draw(&f.baked, &self.baked, &fx))?)
        } else {
            None
        };
        let dynamic = if f.draws_dynamic() {
            let map = passes.time("shadow map", || {
                shadow::render_shadow_soft(&f.dynamic, &f.items, f.light_matrix, SHADOW_SIZE, BIAS)
            })?;
            let fx = techniques::phong::fx::Fx {
                data: f.fx_data(),
                shadow_map: Some((&map, ShadowSampler::default())),
                ..techniques::phong::fx::Fx::NONE
            };
            Some(passes.time("phong + shadows", || draw(&f.dynamic, &self.dynamic, &fx))?)
        } else {
            None
        };
        match (baked, dynamic) {
            (Some(b), None) => Ok(b),
            (None, Some(d)) => Ok(d),
            (Some(mut out), Some(d)) => passes.time("split", || {
                // The dynamic render's columns from the split on (the Vulkan pass's
                // second scissor rectangle).
                let (w, mid) = (width as usize * 4, Frame::split_column(width) as usize * 4);
                for (o, d) in out.chunks_exact_mut(w).zip(d.chunks_exact(w)) {
                    o[mid..].copy_from_slice(&d[mid..]);
                }
                Ok(out)
            }),
            (None, None) => unreachable!("every mode draws a half"),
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
    let msaa = cli.scene.msaa;
    let labels = match cli.mode {
        Mode::Split if !cli.no_labels => vec!["baked".to_owned(), "dynamic".to_owned()],
        _ => Vec::new(),
    };
    scene_app::run_labelled(
        "lightmap",
        &cli.common,
        &cli.frames,
        &cli.window,
        &cli.scene,
        &labels,
        |ctx: &Context, format| {
            let baked_fx = Effects {
                light_map: true,
                ..Effects::NONE
            };
            let dynamic_fx = Effects {
                shadow_2d: true,
                ..Effects::NONE
            };
            let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
            let map = engine::scene::gpu::upload_texture(
                ctx,
                "light map",
                frame.map_size,
                frame.map_size,
                &frame.map_rgba,
                vk::Format::R8G8B8A8_UNORM,
                1,
            )?;
            Ok(Vulkan {
                frame: &frame,
                shadow: ShadowPipeline::new(ctx)?,
                shadow_sampler: shadow::shadow_sampler(ctx, "shadow sampler", true)?,
                baked_pass: PhongPass::with_effects(ctx, format, &[msaa], baked_fx, ccw)?,
                dynamic_pass: PhongPass::with_effects(ctx, format, &[msaa], dynamic_fx, ccw)?,
                baked_gpu: VkScene::upload_with(ctx, &frame.baked, true, &frame.baked_surfaces)?,
                dynamic_gpu: VkScene::upload(ctx, &frame.dynamic, true)?,
                light_map: map,
                light_map_sampler: engine::scene::gpu::create_sampler(ctx, &light_map_sampler())?,
                format,
                msaa,
            })
        },
        || {
            Ok(Soft {
                frame: &frame,
                baked: SoftScene::with_surfaces(&frame.baked, &frame.baked_surfaces)?,
                dynamic: SoftScene::new(&frame.dynamic)?,
                light_map: SoftTexture::new(
                    frame.map_size,
                    frame.map_size,
                    &frame.map_rgba,
                    TextureUse::Data,
                    &light_map_sampler(),
                )?,
                msaa,
            })
        },
    )
}
