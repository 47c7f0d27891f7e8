//! The Phong pass against analytic answers and against the reference, on lavapipe:
//! - normal mapping: a flat quad whose normal map encodes one known tilt, lit by one
//!   directional light, shows at its centre the Lambert term of the tilted normal (plus
//!   the material's tiny specular term, computed the same way), within 1/255 plus sRGB
//!   rounding; with the map off, the untilted value;
//! - MSAA: a white triangle on black at 4x: its resolved edge pixels hold intermediate
//!   values, and equal the reference's resolve of the same triangle.

#![forbid(unsafe_code)]

use engine::executor::{self, Graph};
use engine::glam::{Mat4, Vec3};
use engine::graph::{CompileOptions, ResourceState};
use engine::resources::{Image, ImageDesc};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{ImageData, Light, LightKind, Material, SamplerDesc, Scene, Vertex};
use engine::{readback, vk, Context};
use techniques::phong::{self as sp, PhongPass, SceneLight, SoftScene, View, VkScene};

/// Renders `scene` on lavapipe through the sample library's Phong pass.
fn render_vk(
    ctx: &Context,
    scene: &Scene,
    frame: techniques::phong::FrameData,
    w: u32,
    h: u32,
    msaa: u32,
    normal_maps: bool,
) -> Vec<u8> {
    let format = sp::COLOR_FORMAT;
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let target = Image::new(ctx, "target", ImageDesc::new(format, w, h), usage).unwrap();
    let host = readback::readback_buffer(ctx, &target).unwrap();
    let pass = PhongPass::new(ctx, format, &[msaa]).unwrap();
    let gpu = VkScene::upload(ctx, scene, normal_maps).unwrap();
    let items = scene.draw_items();
    let mut graph = Graph::new();
    let t = graph.import_image("target", &target, ResourceState::UNDEFINED);
    let block = sp::add_frame_block_pass(&mut graph, "frame block", frame).unwrap();
    let extent = vk::Extent2D {
        width: w,
        height: h,
    };
    let out = sp::add_scene_pass(
        &mut graph,
        "phong",
        t,
        format,
        extent,
        msaa,
        [0.0; 4],
        |p| pass.declare(p, &sp::PhongInputs::new(block)),
        |cmd, reads| sp::record_scene(cmd, &pass, &gpu, scene, &reads, &items, msaa),
    )
    .unwrap();
    let buffer = graph.import_buffer("readback", &host, ResourceState::UNDEFINED);
    app::add_readback_pass(&mut graph, "readback", out, buffer).unwrap();
    executor::execute(ctx, graph, CompileOptions::default()).unwrap();
    host.mapped().unwrap().to_vec()
}

fn render_soft(
    scene: &Scene,
    frame: &techniques::phong::FrameData,
    w: u32,
    h: u32,
    msaa: u32,
    normal_maps: bool,
) -> Vec<u8> {
    let soft = SoftScene::new(scene).unwrap();
    let mut target = sp::soft_target(w, h, msaa, [0.0; 4]).unwrap();
    sp::draw_scene_soft(
        &mut target,
        scene,
        &soft,
        frame,
        &scene.draw_items(),
        normal_maps,
        None,
    )
    .unwrap();
    sp::resolve_srgb(&target)
}

/// A camera 2 m in front of the origin looking down -Z.
fn front_view(aspect: f32) -> View {
    View::look_at(
        Vec3::new(0.0, 0.0, 2.0),
        Vec3::ZERO,
        60f32.to_radians(),
        aspect,
        0.1,
        10.0,
    )
}

fn directional(towards: Vec3) -> SceneLight {
    // A light's node looks down its -Z: aim it along `towards`.
    let world = Mat4::look_at_rh(Vec3::ZERO, towards, Vec3::Y).inverse();
    SceneLight {
        light: Light {
            name: "sun".into(),
            kind: LightKind::Directional,
            color: [1.0; 3],
            intensity: 1.0,
            range: None,
        },
        world,
    }
}

/// The analytic colour byte for normal `n`, light along `l` (travel direction), view
/// vector `v`, white diffuse 1 and the material's specular/shininess.
fn expected_byte(n: Vec3, travel: Vec3, v: Vec3, material: &Material) -> f64 {
    let p = material.phong();
    let l = -travel.normalize();
    let diffuse = n.dot(l).max(0.0) as f64;
    let h = (l + v).normalize();
    let spec = if diffuse > 0.0 {
        (n.dot(h).max(0.0) as f64).powf(p.shininess as f64) * p.specular as f64
    } else {
        0.0
    };
    let c = (diffuse * p.diffuse[0] as f64 + spec).clamp(0.0, 1.0);
    let s = if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    s * 255.0
}

/// Renders a 2x2 m quad facing the camera whose normal map holds the one texel
/// `tangent_normal` (tangent space: x along +u, y toward the image top), with uv
/// `repeat` (negative u mirrors it), lit by one directional light travelling along
/// `travel`; returns (expected map on, expected map off, [lavapipe on, off, reference on,
/// off]) for the centre pixel.
fn tilted_quad(
    name: &str,
    tangent_normal: Vec3,
    repeat: [f32; 2],
    travel: Vec3,
    world_normal: impl Fn(Vec3) -> Vec3,
) -> (f64, f64, [f64; 4]) {
    let enc = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
    let texel = [
        enc(tangent_normal.x),
        enc(tangent_normal.y),
        enc(tangent_normal.z),
        255,
    ];
    // What the texel decodes to is the tilt the shader sees.
    let decoded = (Vec3::new(texel[0] as f32, texel[1] as f32, texel[2] as f32) / 255.0 * 2.0
        - 1.0)
        .normalize();
    let map = ImageData {
        name: "tilt".into(),
        width: 4,
        height: 4,
        rgba8: texel.repeat(16),
    };
    let mut b = SceneBuilder::new(name);
    let nearest = SamplerDesc {
        mag: engine::scene::Filter::Nearest,
        min: engine::scene::Filter::Nearest,
        mipmap: None,
        ..SamplerDesc::default()
    };
    let t = b.texture(map, nearest);
    let material = Material {
        metallic: 0.0,
        roughness: 1.0,
        ..proc::material("tilted", None, Some(t), 1.0)
    };
    let m = b.material(material.clone());
    b.object("quad", proc::quad(2.0, 2.0, repeat, m), Mat4::IDENTITY);
    let scene = b.scene;
    let (w, h) = (64, 64);
    let frame = sp::frame_data(&front_view(1.0), [0.0; 3], &[directional(travel)]).unwrap();
    let v = Vec3::Z; // the centre pixel's view vector
    let on = expected_byte(world_normal(decoded), travel, v, &material);
    let off = expected_byte(Vec3::Z, travel, v, &material);
    let centre = |px: &[u8]| px[((h / 2 * w + w / 2) * 4) as usize] as f64;
    let (vk_on, vk_off) = integration::with_lavapipe_context(name, |ctx| {
        (
            render_vk(ctx, &scene, frame, w, h, 1, true),
            render_vk(ctx, &scene, frame, w, h, 1, false),
        )
    });
    let soft_on = render_soft(&scene, &frame, w, h, 1, true);
    let soft_off = render_soft(&scene, &frame, w, h, 1, false);
    let got = [
        centre(&vk_on),
        centre(&vk_off),
        centre(&soft_on),
        centre(&soft_off),
    ];
    println!(
        "{name}: expected {on:.2} (map on) / {off:.2} (off); lavapipe {} / {}, reference {} / {}",
        got[0], got[1], got[2], got[3]
    );
    (on, off, got)
}

fn assert_centre(name: &str, on: f64, off: f64, got: [f64; 4]) {
    // 1/255 for the lighting plus 0.5 for rounding the sRGB encoding to a byte.
    for (what, g, want) in [
        ("lavapipe, map on", got[0], on),
        ("lavapipe, map off", got[1], off),
        ("reference, map on", got[2], on),
        ("reference, map off", got[3], off),
    ] {
        assert!(
            (g - want).abs() <= 1.5,
            "{name}, {what}: centre {g}, expected {want:.2}"
        );
    }
}

#[test]
fn normal_map_tilt_gives_the_lambert_term_of_the_tilted_normal() {
    // The generated tangent frame of the quad (uv (0,0) at its top left): t = +X and
    // b = w * cross(n, t) = +Y, the image's top.
    let q = proc::quad(2.0, 2.0, [1.0, 1.0], 0);
    let v0: Vertex = q.vertices[0];
    let bitangent =
        Vec3::from(v0.normal).cross(Vec3::new(v0.tangent[0], v0.tangent[1], v0.tangent[2]))
            * v0.tangent[3];
    assert!(
        (bitangent - Vec3::Y).length() < 1e-5,
        "tangent {:?} gives bitangent {bitangent}",
        v0.tangent
    );
    // n = normalize(0, 0.5, 1): tilted toward the image top, which is world +Y; light
    // travelling down and into the quad from above the camera.
    let travel = Vec3::new(0.0, -1.0, -1.0).normalize();
    let (on, off, got) = tilted_quad(
        "phong_normal_map",
        Vec3::new(0.0, 0.5, 1.0).normalize(),
        [1.0, 1.0],
        travel,
        |n| n,
    );
    assert!(on - off > 20.0, "the tilt must be visible: {on} vs {off}");
    assert_centre("tilt toward the image top", on, off, got);
}

#[test]
fn mirrored_uvs_mirror_the_tangent_frame() {
    // u runs from 0 to -1 across the quad (mirrored): +u is world -X, so a map tilted
    // toward +u tilts the world normal toward -X, lit by a light from the -X side.
    let q = proc::quad(2.0, 2.0, [-1.0, 1.0], 0);
    let v0: Vertex = q.vertices[0];
    // The bitangent still points to the image top (+Y): w * cross(+Z, -X) = -w * Y, w = -1.
    assert_eq!(
        v0.tangent,
        [-1.0, 0.0, 0.0, -1.0],
        "mirrored u: tangent along -X"
    );
    let travel = Vec3::new(1.0, 0.0, -1.0).normalize();
    let (on, off, got) = tilted_quad(
        "phong_mirrored_uvs",
        Vec3::new(0.5, 0.0, 1.0).normalize(),
        [-1.0, 1.0],
        travel,
        |n| Vec3::new(-n.x, n.y, n.z),
    );
    assert!(on - off > 20.0, "the tilt must be visible: {on} vs {off}");
    assert_centre("mirrored uvs", on, off, got);
}

#[test]
fn msaa_edges_resolve_to_intermediate_values_equal_to_the_reference() {
    // A white triangle (ambient 1, no lights) on black, at 4x.
    let mut b = SceneBuilder::new("triangle");
    let m = b.material(Material {
        metallic: 0.0,
        ..Material::default()
    });
    let vtx = |x: f32, y: f32| Vertex {
        position: [x, y, 0.0],
        normal: [0.0, 0.0, 1.0],
        tangent: [1.0, 0.0, 0.0, 1.0],
        uv0: [0.0; 2],
        uv1: [0.0; 2],
        color: [1.0; 4],
    };
    let mut bounds = engine::scene::Aabb::EMPTY;
    let vertices = vec![vtx(-0.9, -0.7), vtx(0.8, -0.5), vtx(-0.3, 0.85)];
    for v in &vertices {
        bounds.grow(Vec3::from(v.position));
    }
    b.object(
        "triangle",
        engine::scene::Primitive {
            vertices,
            indices: None,
            material: Some(m),
            bounds,
        },
        Mat4::IDENTITY,
    );
    let scene = b.scene;
    let (w, h) = (48, 48);
    // Ambient light alone: diffuse (1 - 0.5 x 0) x ambient 1 = white.
    let frame = sp::frame_data(&front_view(1.0), [1.0; 3], &[]).unwrap();
    let vk = integration::with_lavapipe_context("phong_msaa", |ctx| {
        render_vk(ctx, &scene, frame, w, h, 4, true)
    });
    let soft = render_soft(&scene, &frame, w, h, 4, true);
    let mut intermediate = 0;
    let mut differing = Vec::new();
    for (i, (a, r)) in vk.chunks_exact(4).zip(soft.chunks_exact(4)).enumerate() {
        if a[0] != 0 && a[0] != 255 {
            intermediate += 1;
        }
        if a != r {
            differing.push((i as u32 % w, i as u32 / w, a.to_vec(), r.to_vec()));
        }
    }
    println!(
        "msaa: {intermediate} edge pixels with intermediate values; {} differ from the reference",
        differing.len()
    );
    assert!(
        intermediate >= 60,
        "only {intermediate} intermediate edge pixels"
    );
    assert!(
        differing.is_empty(),
        "pixels differing (x, y, lavapipe, reference): {:?}",
        &differing[..differing.len().min(8)]
    );
}
