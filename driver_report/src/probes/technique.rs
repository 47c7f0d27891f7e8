//! The techniques' pictures: each technique called through the `techniques` library, once
//! on the device under test (its Vulkan half) and once on the reference rasteriser (its
//! software half), with the same scene and the same parameters. No sample binary is run:
//! the device half runs in a process of the report's own (`--technique ID`), so that a
//! driver that crashes on one technique fails that probe alone.

use anyhow::Result;
use engine::glam::{Mat4, Vec3};
use engine::graph::{AccessType, ResourceState};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{LightKind, Material};
use engine::{readback, vk, Context};
use techniques::lit::{self, LitParams, Shadows, SoftLitParams, SoftShadows};
use techniques::phong::{Effects, PhongPass, COLOR_FORMAT};
use techniques::shadow::{self, CubeShadowParams, ShadowParams};
use techniques::sky::{self, twin::SkyCube, SkyPass};
use techniques::{msaa, offscreen::Offscreen};
use techniques::{LitScene, SceneLight, SoftLitScene, View, VkLitScene};

/// One technique picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Technique {
    /// A spot light's 2D shadow map, 3x3 PCF with linear comparisons.
    SpotShadow,
    /// A directional light's 2D shadow map (orthographic, fitted to the scene).
    DirectionalShadow,
    /// A point light's cube shadow map (six face passes).
    PointShadow,
    /// The sky box behind a lit, shadowed scene, in one pass.
    SkyAndShadow,
    /// The spot shadow scene at 4x MSAA, resolved at the end of the pass.
    Msaa4,
}

/// Every technique picture, in report order.
pub const ALL: [Technique; 5] = [
    Technique::SpotShadow,
    Technique::DirectionalShadow,
    Technique::PointShadow,
    Technique::SkyAndShadow,
    Technique::Msaa4,
];

/// The pictures' size.
pub const SIZE: (u32, u32) = (160, 90);

/// Sky cube faces' size.
const SKY_SIZE: u32 = 64;

impl Technique {
    /// The probe's name under `techniques/`.
    pub fn id(self) -> &'static str {
        match self {
            Technique::SpotShadow => "spot_shadow",
            Technique::DirectionalShadow => "directional_shadow",
            Technique::PointShadow => "point_shadow",
            Technique::SkyAndShadow => "sky_and_shadow",
            Technique::Msaa4 => "msaa_4x",
        }
    }

    /// What the picture shows and which library calls make it.
    pub fn describe(self) -> &'static str {
        match self {
            Technique::SpotShadow => {
                "a box above a plane under a tilted spot light: shadow::add_spot_shadow \
                 (2048² D16, bias 1.25/1.75, 3x3 PCF, linear comparisons) and \
                 lit::add_lit_pass, at 1x"
            }
            Technique::DirectionalShadow => {
                "the same box under a sun shining the same way: \
                 shadow::add_directional_shadow and lit::add_lit_pass, at 1x"
            }
            Technique::PointShadow => {
                "a closed room lit by a point light with six occluders, one per axis: \
                 shadow::add_point_shadow (six 512² D16 faces) and lit::add_lit_pass, at 1x"
            }
            Technique::SkyAndShadow => {
                "the spot-shadowed box seen from low down, the sky box drawn first in the \
                 same pass (LitParams::sky), at 1x"
            }
            Technique::Msaa4 => {
                "the spot-shadowed box at 4x MSAA, resolved into the single-sample target \
                 at the end of the pass (msaa::add_pass; the reference's msaa::resolve_srgb)"
            }
        }
    }

    fn samples(self) -> u32 {
        if self == Technique::Msaa4 {
            4
        } else {
            1
        }
    }

    fn effects(self) -> Effects {
        Effects {
            shadow_2d: self != Technique::PointShadow,
            shadow_cube: self == Technique::PointShadow,
            ..Effects::NONE
        }
    }

    fn scene(self) -> LitScene {
        let t = shadow::TEST_TILTED;
        match self {
            Technique::PointShadow => point_room(),
            Technique::DirectionalShadow => LitScene::new(t.scene(), vec![t.light(true)], [0.1; 3]),
            _ => LitScene::new(t.scene(), vec![t.light(false)], [0.1; 3]),
        }
    }

    fn view(self, width: u32, height: u32) -> View {
        let aspect = width as f32 / height as f32;
        let (eye, at, fov) = match self {
            Technique::PointShadow => (Vec3::new(1.2, 1.9, 2.4), Vec3::new(0.0, 1.2, 0.0), 75.0),
            Technique::SkyAndShadow => (Vec3::new(2.6, 0.9, 2.6), Vec3::new(0.0, 0.6, 0.0), 60.0),
            _ => (Vec3::new(2.4, 3.2, 3.4), Vec3::new(0.2, 0.2, -0.2), 45.0),
        };
        View::look_at(eye, at, f32::to_radians(fov), aspect, 0.05, 30.0)
    }
}

const CUBE: CubeShadowParams = CubeShadowParams {
    light: 0,
    size: 512,
    format: shadow::ShadowFormat::D16,
    bias: shadow::Bias {
        constant: 2.0,
        slope: 2.0,
    },
    near: 0.05,
    far: Some(7.0),
};

/// A closed 5 x 3 x 5 room (seen from inside: double-sided) with a point light and six
/// small occluders around it, each off its axis in its own way (`shadow::OMNI_*`).
fn point_room() -> LitScene {
    let mut b = SceneBuilder::new("point shadow room");
    let walls = b.material(Material {
        double_sided: true,
        ..proc::material("walls", None, None, 0.9)
    });
    let room = Vec3::new(5.0, 3.0, 5.0);
    let centre = Mat4::from_translation(Vec3::new(0.0, room.y * 0.5, 0.0));
    b.object("room", proc::cuboid(room, [1.0, 1.0], walls), centre);
    let blocks = b.material(Material {
        base_color_factor: [0.8, 0.3, 0.2, 1.0],
        ..proc::material("occluders", None, None, 0.5)
    });
    for (i, o) in shadow::OMNI_OCCLUDERS.iter().enumerate() {
        let at = Mat4::from_translation(shadow::OMNI_LIGHT + *o);
        let name = format!("occluder {}", shadow::FACE_NAMES[i]);
        b.object(
            &name,
            proc::cuboid(Vec3::splat(0.22), [1.0, 1.0], blocks),
            at,
        );
    }
    let at = Mat4::from_translation(shadow::OMNI_LIGHT);
    let bulb = SceneLight::new("bulb", LightKind::Point, [1.0, 0.9, 0.75], 5.0, at);
    LitScene::new(b.scene, vec![bulb], [0.05, 0.05, 0.06])
}

/// One pass's output, read back after the frame: what the first-diverging-pass
/// comparison looks at.
#[derive(Debug, Clone, PartialEq)]
pub struct PassImage {
    /// Which pass and what it wrote, e.g. "spot shadow map (2048x2048 D16)".
    pub name: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// The texels, rows top to bottom.
    pub texels: Texels,
}

/// A pass output's texels.
#[derive(Debug, Clone, PartialEq)]
pub enum Texels {
    /// `D16_UNORM` codes (a shadow map or one cube face).
    D16(Vec<u16>),
    /// RGBA8 (the lit picture).
    Rgba8(Vec<u8>),
}

impl PassImage {
    fn d16(name: String, size: u32, codes: Vec<u16>) -> PassImage {
        PassImage {
            name,
            width: size,
            height: size,
            texels: Texels::D16(codes),
        }
    }
}

fn pass_name(t: Technique, face: Option<usize>, size: u32) -> String {
    match face {
        Some(f) => format!(
            "cube shadow face {} ({size}x{size} D16)",
            shadow::FACE_NAMES[f]
        ),
        None if t == Technique::DirectionalShadow => {
            format!("directional shadow map ({size}x{size} D16)")
        }
        None => format!("spot shadow map ({size}x{size} D16)"),
    }
}

fn lit_name(t: Technique) -> &'static str {
    if t == Technique::Msaa4 {
        "lit pass (4x, resolved)"
    } else {
        "lit pass"
    }
}

fn u16s(bytes: &[u8]) -> Vec<u16> {
    bytes
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect()
}

/// Splits what [`render_device_passes`] or [`render_reference_passes`] returned into
/// the depth passes and the picture (RGBA8, rows top to bottom), the last pass.
pub fn split_picture(
    t: Technique,
    mut passes: Vec<PassImage>,
) -> Result<(Vec<PassImage>, Vec<u8>)> {
    match passes.pop().map(|p| p.texels) {
        Some(Texels::Rgba8(rgba)) => Ok((passes, rgba)),
        _ => anyhow::bail!("{}: the last pass is not the picture", t.id()),
    }
}

/// Every pass's output on `ctx`'s device, in the order the frame runs them: the shadow
/// map (or the six cube faces), then the lit picture.
pub fn render_device_passes(
    ctx: &Context,
    t: Technique,
    width: u32,
    height: u32,
) -> Result<Vec<PassImage>> {
    let scene = VkLitScene::new(ctx, t.scene())?;
    let samples = t.samples();
    let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
    let phong = PhongPass::with_effects(ctx, COLOR_FORMAT, &[samples], t.effects(), ccw)?;
    let sky = match t {
        Technique::SkyAndShadow => {
            let faces = sky::sky_faces(SKY_SIZE);
            Some(SkyPass::new(
                ctx,
                COLOR_FORMAT,
                &[samples],
                SKY_SIZE,
                &faces,
            )?)
        }
        _ => None,
    };
    let out = Offscreen::new(ctx, t.id(), width, height, COLOR_FORMAT)?;
    // The shadow map's texels are read back too, one buffer per layer.
    let (layers, size) = if t == Technique::PointShadow {
        (6, CUBE.size)
    } else {
        (1, ShadowParams::default().size)
    };
    let bytes = 2 * u64::from(size) * u64::from(size);
    let usage = vk::BufferUsageFlags::TRANSFER_DST;
    let hosts = (0..layers)
        .map(|l| readback::host_buffer(ctx, &format!("shadow readback {l}"), bytes, usage))
        .collect::<engine::Result<Vec<_>>>()?;
    let mut graph = engine::executor::Graph::new();
    let target = out.target(&mut graph, samples);
    let (map, cube);
    let (shadows, depth) = if t == Technique::PointShadow {
        cube = shadow::add_point_shadow(&mut graph, &scene, &CUBE)?;
        let m = cube.map;
        let s = Shadows {
            map_2d: None,
            cube: Some(&cube),
        };
        (s, m)
    } else {
        map = shadow::add_light_shadow(&mut graph, &scene, &ShadowParams::default())?;
        if map.size != size {
            anyhow::bail!("{}: the shadow map is {}², not {size}²", t.id(), map.size);
        }
        let m = map.map;
        let s = Shadows {
            map_2d: Some(&map),
            cube: None,
        };
        (s, m)
    };
    for (layer, host) in hosts.iter().enumerate() {
        let name = format!("shadow readback {layer}");
        let buffer = graph.import_buffer(&name, host, ResourceState::UNDEFINED);
        let mut pass = graph.add_pass(&name);
        pass.read(depth, AccessType::TransferSrc)?;
        pass.write_buffer(buffer, AccessType::TransferDst)?;
        // The host reads the buffer after the graph, which the graph cannot see.
        pass.side_effect();
        let layer = layer as u32;
        pass.record(move |cmd| cmd.copy_image_layer_to_buffer(depth, layer, buffer.into(), 0));
    }
    let params = LitParams {
        sky: sky.as_ref(),
        name: "technique",
        ..LitParams::new(target, t.view(width, height))
    };
    let image = lit::add_lit_pass(&mut graph, &scene, &phong, &params, shadows)?;
    let picture = out.finish(ctx, graph, image)?;
    let mut passes = Vec::new();
    for (layer, host) in hosts.iter().enumerate() {
        let bytes = host
            .mapped()
            .ok_or_else(|| anyhow::anyhow!("the shadow readback buffer is not mapped"))?;
        let face = (layers == 6).then_some(layer);
        passes.push(PassImage::d16(pass_name(t, face, size), size, u16s(bytes)));
    }
    passes.push(PassImage {
        name: lit_name(t).into(),
        width,
        height,
        texels: Texels::Rgba8(picture),
    });
    Ok(passes)
}

/// A depth the reference's sampler reads back as the `D16_UNORM` code it was decoded
/// from (`d16_to_float_lavapipe` is one rounded multiply, so rounding inverts it).
fn d16_code(depth: f32) -> u16 {
    (f64::from(depth) * 65535.0).round().clamp(0.0, 65535.0) as u16
}

/// [`render_device_passes`] on the reference rasteriser, through the techniques'
/// software halves.
pub fn render_reference_passes(t: Technique, width: u32, height: u32) -> Result<Vec<PassImage>> {
    let scene = SoftLitScene::new(t.scene())?;
    let sky = (t == Technique::SkyAndShadow).then(|| SkyCube {
        size: SKY_SIZE,
        faces: sky::sky_faces(SKY_SIZE),
    });
    let (map, cube);
    let mut passes = Vec::new();
    let shadows = if t == Technique::PointShadow {
        cube = shadow::point_shadow_soft(&scene, &CUBE)?;
        for (f, face) in cube.map.faces.iter().enumerate() {
            let codes = face.iter().map(|&d| d16_code(d)).collect();
            passes.push(PassImage::d16(
                pass_name(t, Some(f), cube.size),
                cube.size,
                codes,
            ));
        }
        SoftShadows {
            map_2d: None,
            cube: Some(&cube),
        }
    } else {
        map = shadow::light_shadow_soft(&scene, &ShadowParams::default())?;
        if !map.map.is_unorm() {
            anyhow::bail!("{}: the reference's shadow map is not D16", t.id());
        }
        let codes = map.map.texels().iter().map(|&d| d16_code(d)).collect();
        passes.push(PassImage::d16(
            pass_name(t, None, map.size),
            map.size,
            codes,
        ));
        SoftShadows {
            map_2d: Some(&map),
            cube: None,
        }
    };
    let params = SoftLitParams {
        sky: sky.as_ref(),
        ..SoftLitParams::new(width, height, t.samples(), t.view(width, height))
    };
    let target = lit::draw_lit_soft(&scene, &params, shadows)?;
    passes.push(PassImage {
        name: lit_name(t).into(),
        width,
        height,
        texels: Texels::Rgba8(msaa::resolve_srgb(&target)),
    });
    Ok(passes)
}

/// The files [`write_passes`] writes beside the picture `png`: a list of the passes and
/// one 16-bit PNG per depth pass.
fn pass_files(png: &std::path::Path, i: usize) -> (std::path::PathBuf, std::path::PathBuf) {
    let list = png.with_extension("passes.json");
    (list, png.with_extension(format!("pass{i}.png")))
}

/// Writes the depth passes of `passes` beside the picture `png` (lossless: `D16` codes
/// as 16-bit grey PNGs), for the report's process to compare pass by pass.
pub fn write_passes(png: &std::path::Path, passes: &[PassImage]) -> Result<()> {
    let mut names = Vec::new();
    for p in passes {
        if let Texels::D16(codes) = &p.texels {
            let (_, file) = pass_files(png, names.len());
            let img = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(
                p.width,
                p.height,
                codes.clone(),
            )
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: {} codes for {}x{}",
                    p.name,
                    codes.len(),
                    p.width,
                    p.height
                )
            })?;
            img.save(&file)
                .map_err(|e| anyhow::anyhow!("writing {}: {e}", file.display()))?;
            names.push(p.name.clone());
        }
    }
    let (list, _) = pass_files(png, 0);
    std::fs::write(&list, serde_json::to_string(&names)?)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", list.display()))?;
    Ok(())
}

/// Reads what [`write_passes`] wrote beside `png` (the depth passes, in order), and
/// removes the files.
pub fn read_passes(png: &std::path::Path) -> Result<Vec<PassImage>> {
    let (list, _) = pass_files(png, 0);
    let text = std::fs::read_to_string(&list)
        .map_err(|e| anyhow::anyhow!("reading {}: {e}", list.display()))?;
    let names: Vec<String> = serde_json::from_str(&text)?;
    let _ = std::fs::remove_file(&list);
    let mut out = Vec::new();
    for (i, name) in names.into_iter().enumerate() {
        let (_, file) = pass_files(png, i);
        let img = image::open(&file)
            .map_err(|e| anyhow::anyhow!("reading {}: {e}", file.display()))?
            .to_luma16();
        let _ = std::fs::remove_file(&file);
        out.push(PassImage {
            name,
            width: img.width(),
            height: img.height(),
            texels: Texels::D16(img.into_raw()),
        });
    }
    Ok(out)
}
