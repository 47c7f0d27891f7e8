//! The one-call technique API (`techniques::shadow::add_*_shadow`, `techniques::lit`) on
//! both backends: each call's Vulkan half on lavapipe and its software half on the
//! reference, with the same parameters, give the same bytes, for both shadow-map
//! formats; and a call given the wrong light, a Phong pass without the maps' effects, or
//! a Phong variant given what its shaders do not read (or not given what they do), fails
//! with an error naming what is wrong.

#![forbid(unsafe_code)]

use engine::glam::Vec3;
use engine::vk;
use integration::with_validated_context;
use techniques::lit::{self, LitParams, Shadows, SoftLitParams, SoftShadows};
use techniques::phong::{Effects, PhongPass, COLOR_FORMAT};
use techniques::shadow::{self, CubeShadowParams, ShadowFormat, ShadowParams, TEST_TILTED};
use techniques::{msaa, offscreen::Offscreen, LitScene, SoftLitScene, View, VkLitScene};

const W: u32 = 96;
const H: u32 = 64;
/// The test scene's lit floor is 1 + ambient; its shadow the ambient 0.1 alone, which an
/// `_SRGB` target stores as 89.
const SHADOW_BYTE: u8 = 89;

fn view() -> View {
    let eye = Vec3::new(2.4, 3.2, 3.4);
    let at = Vec3::new(0.2, 0.2, -0.2);
    View::look_at(eye, at, 45f32.to_radians(), W as f32 / H as f32, 0.05, 30.0)
}

fn scene(sun: bool) -> LitScene {
    let t = TEST_TILTED;
    LitScene::new(t.scene(), vec![t.light(sun)], [0.1; 3])
}

/// The 2D shadow of `scene`'s light with `params` through both halves, the lit pass with
/// a `depth` depth buffer: (device, reference).
fn both_2d(
    ctx: &engine::Context,
    lit: LitScene,
    params: &ShadowParams,
    depth: vk::Format,
) -> (Vec<u8>, Vec<u8>) {
    let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
    let effects = Effects {
        shadow_2d: true,
        ..Effects::NONE
    };
    let formats = (COLOR_FORMAT, depth);
    let phong = PhongPass::with_formats(ctx, formats, &[1], effects, ccw).unwrap();
    let vk_scene = VkLitScene::new(ctx, lit.clone()).unwrap();
    let out = Offscreen::new(ctx, "technique call", W, H, COLOR_FORMAT).unwrap();
    let mut graph = engine::executor::Graph::new();
    let target = msaa::Target {
        depth_format: depth,
        ..out.target(&mut graph, 1)
    };
    let map = shadow::add_light_shadow(&mut graph, &vk_scene, params).unwrap();
    let shadows = Shadows {
        map_2d: Some(&map),
        cube: None,
    };
    let params_vk = LitParams::new(target, view());
    let image = lit::add_lit_pass(&mut graph, &vk_scene, &phong, &params_vk, shadows).unwrap();
    let device = out.finish(ctx, graph, image).unwrap();

    let soft = SoftLitScene::new(lit).unwrap();
    let map = shadow::light_shadow_soft(&soft, params).unwrap();
    let shadows = SoftShadows {
        map_2d: Some(&map),
        cube: None,
    };
    let soft_params = SoftLitParams {
        depth_format: depth,
        ..SoftLitParams::new(W, H, 1, view())
    };
    let target = lit::draw_lit_soft(&soft, &soft_params, shadows).unwrap();
    (device, msaa::resolve_srgb(&target))
}

fn differing(a: &[u8], b: &[u8]) -> usize {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count()
}

fn shadowed(rgba: &[u8]) -> usize {
    rgba.chunks_exact(4)
        .filter(|p| p[..3] == [SHADOW_BYTE; 3])
        .count()
}

#[test]
fn spot_and_sun_shadows_agree_on_both_backends_in_both_formats() {
    with_validated_context("technique calls: 2D shadows", |ctx| {
        for sun in [false, true] {
            for format in [ShadowFormat::D16, ShadowFormat::D32] {
                let params = ShadowParams {
                    size: 512,
                    format,
                    ..ShadowParams::default()
                };
                let (device, soft) = both_2d(ctx, scene(sun), &params, msaa::DEFAULT_DEPTH_FORMAT);
                let what = format!("sun {sun}, {format:?}");
                assert_eq!(differing(&device, &soft), 0, "{what}");
                // The box's shadow is on the floor: tens of pixels at the ambient alone
                // (the sun's is the box's own size, the near spot's magnified).
                let n = shadowed(&device);
                assert!((20..2000).contains(&n), "{what}: {n} shadowed pixels");
            }
        }
    });
}

/// The scene pass's depth format is a parameter too: with a D16 depth buffer (pipelines
/// and target) both halves still give the same bytes.
#[test]
fn a_d16_scene_depth_buffer_agrees_on_both_backends() {
    with_validated_context("technique calls: D16 scene depth", |ctx| {
        let params = ShadowParams {
            size: 512,
            ..ShadowParams::default()
        };
        let (device, soft) = both_2d(ctx, scene(false), &params, vk::Format::D16_UNORM);
        assert_eq!(differing(&device, &soft), 0);
        let n = shadowed(&device);
        assert!((20..2000).contains(&n), "{n} shadowed pixels");
    });
}

#[test]
fn the_point_shadow_agrees_on_both_backends_in_d32() {
    with_validated_context("technique calls: point shadow", |ctx| {
        // The tilted test box lit by a point light in place of the spot.
        let t = TEST_TILTED;
        let at = engine::glam::Mat4::from_translation(t.light);
        let bulb =
            techniques::SceneLight::new("bulb", engine::scene::LightKind::Point, [1.0; 3], 9.0, at);
        let lit = LitScene::new(t.scene(), vec![bulb], [0.1; 3]);
        let params = CubeShadowParams {
            size: 256,
            format: ShadowFormat::D32,
            ..CubeShadowParams::default()
        };
        let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
        let effects = Effects {
            shadow_cube: true,
            ..Effects::NONE
        };
        let phong = PhongPass::with_effects(ctx, COLOR_FORMAT, &[1], effects, ccw).unwrap();
        let vk_scene = VkLitScene::new(ctx, lit.clone()).unwrap();
        let out = Offscreen::new(ctx, "point shadow", W, H, COLOR_FORMAT).unwrap();
        let mut graph = engine::executor::Graph::new();
        let target = out.target(&mut graph, 1);
        let cube = shadow::add_point_shadow(&mut graph, &vk_scene, &params).unwrap();
        let shadows = Shadows {
            map_2d: None,
            cube: Some(&cube),
        };
        let lit_params = LitParams::new(target, view());
        let image = lit::add_lit_pass(&mut graph, &vk_scene, &phong, &lit_params, shadows).unwrap();
        let device = out.finish(ctx, graph, image).unwrap();

        let soft = SoftLitScene::new(lit).unwrap();
        let cube = shadow::point_shadow_soft(&soft, &params).unwrap();
        let shadows = SoftShadows {
            map_2d: None,
            cube: Some(&cube),
        };
        let target =
            lit::draw_lit_soft(&soft, &SoftLitParams::new(W, H, 1, view()), shadows).unwrap();
        let reference = msaa::resolve_srgb(&target);
        assert_eq!(differing(&device, &reference), 0);
        let n = shadowed(&device);
        assert!((100..2000).contains(&n), "{n} shadowed pixels");
    });
}

#[test]
fn a_shadow_of_the_wrong_light_is_an_error_naming_the_light() {
    let soft = SoftLitScene::new(scene(true)).unwrap();
    let e = shadow::spot_shadow_soft(&soft, &ShadowParams::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "light 0 (`sun`) is a directional light, not a spot light"
    );
    let params = ShadowParams {
        light: 3,
        ..ShadowParams::default()
    };
    let e = shadow::light_shadow_soft(&soft, &params).unwrap_err();
    assert_eq!(e.to_string(), "light 3: the scene has 1 lights");
    let e = shadow::point_shadow_soft(&soft, &CubeShadowParams::default()).unwrap_err();
    assert!(e.to_string().contains("not a point light"), "{e}");
    let params = ShadowParams {
        size: 0,
        ..ShadowParams::default()
    };
    let e = shadow::light_shadow_soft(&soft, &params).unwrap_err();
    assert!(e.to_string().contains("shadow map size 0"), "{e}");
}

#[test]
fn a_phong_pass_built_for_another_pass_is_an_error_naming_the_pass() {
    with_validated_context("technique calls: effects mismatch", |ctx| {
        let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
        let plain = PhongPass::with_effects(ctx, COLOR_FORMAT, &[1], Effects::NONE, ccw).unwrap();
        let vk_scene = VkLitScene::new(ctx, scene(false)).unwrap();
        let out = Offscreen::new(ctx, "mismatch", W, H, COLOR_FORMAT).unwrap();
        let mut graph = engine::executor::Graph::new();
        let target = out.target(&mut graph, 1);
        let map = shadow::add_spot_shadow(&mut graph, &vk_scene, &ShadowParams::default()).unwrap();
        let shadows = Shadows {
            map_2d: Some(&map),
            cube: None,
        };
        let params = LitParams {
            name: "lit floor",
            ..LitParams::new(target, view())
        };
        // Built for D32 depth, drawn into a pass with D16 depth.
        let d16 = LitParams {
            target: msaa::Target {
                depth_format: vk::Format::D16_UNORM,
                ..target
            },
            ..params.clone()
        };
        let e = lit::add_lit_pass(&mut graph, &vk_scene, &plain, &d16, Shadows::default())
            .expect_err("a D32 Phong pass cannot draw into a D16 pass");
        assert_eq!(
            e.to_string(),
            "lit pass `lit floor`: its depth buffer is D16_UNORM, the Phong pass is built for \
             D32_SFLOAT"
        );
        let e = lit::add_lit_pass(&mut graph, &vk_scene, &plain, &params, shadows)
            .expect_err("a plain Phong pass cannot read a shadow map");
        let e = e.to_string();
        assert!(
            e.starts_with("lit pass `lit floor`: the Phong pass has effects")
                && e.contains("shadow_2d: true"),
            "{e}"
        );
    });
}

/// What a Phong variant reads comes from its reflection: a shadow variant given no shadow
/// map, or given an environment map it does not read, is refused while the pass is
/// declared, naming the pass, the variant and the binding; the environment-only variant
/// reads no effects block, so the pass declares none.
#[test]
fn a_phong_variant_refuses_resources_its_shaders_do_not_declare_and_needs_those_they_do() {
    with_validated_context("technique calls: phong declare", |ctx| {
        use engine::graph::ImageDesc;
        use techniques::phong::{PhongInputs, VkFx};
        let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
        let key = |shadow_2d, env| Effects {
            shadow_2d,
            env,
            ..Effects::NONE
        };
        let spot = PhongPass::with_effects(ctx, COLOR_FORMAT, &[1], key(true, false), ccw).unwrap();
        let env_only =
            PhongPass::with_effects(ctx, COLOR_FORMAT, &[1], key(false, true), ccw).unwrap();
        let vk_scene = VkLitScene::new(ctx, scene(false)).unwrap();
        let sampler = vk_scene.compare_sampler(shadow::ShadowFilter::Linear);
        let mut graph = engine::executor::Graph::new();
        // Only declared, never run: any written buffer and images will do.
        let block = techniques::phong::add_block_pass(&mut graph, "block", [0.0f32; 4]).unwrap();
        let map = graph.create_image("map", ImageDesc::new(COLOR_FORMAT, 4, 4));
        let cube = graph.create_image("env", ImageDesc::new(COLOR_FORMAT, 4, 4));
        let (map, cube) = {
            let mut fill = graph.add_pass("fill");
            let clear = Some(engine::graph::ClearValue::Color([0.0; 4]));
            let map = fill.color_attachment(map, clear).unwrap();
            (map, fill.color_attachment(cube, clear).unwrap())
        };
        let fx = VkFx {
            block,
            shadow_map: None,
            shadow_cube: None,
            env: None,
            light_map: None,
        };
        let declare = |graph: &mut engine::executor::Graph<'_>, pass: &PhongPass, fx: VkFx<'_>| {
            let mut p = graph.add_pass("lit");
            let inputs = PhongInputs {
                fx: Some(fx),
                ..PhongInputs::new(block)
            };
            let before = p.access_count();
            pass.declare(&mut p, &inputs)
                .map(|_| p.access_count() - before)
                .map_err(|e| e.to_string())
        };
        assert_eq!(
            declare(&mut graph, &spot, fx),
            Err("pass `lit`: the Phong variant phong.frag FX_SHADOW_2D reads set 2 binding 1 (`shadow_map`), a 2D shadow map, which the frame does not give".into())
        );
        let both = VkFx {
            shadow_map: Some((map, sampler)),
            env: Some((cube, sampler)),
            ..fx
        };
        assert_eq!(
            declare(&mut graph, &spot, both),
            Err("pass `lit`: the frame gives an environment map for set 2 binding 3, which the Phong variant phong.frag FX_SHADOW_2D does not read".into())
        );
        // The frame block in two stages, the effects block, the shadow map: 4 accesses.
        let right = VkFx { env: None, ..both };
        assert_eq!(declare(&mut graph, &spot, right), Ok(4));
        // The frame block in two stages and the environment map: no effects block.
        let env = VkFx {
            env: Some((cube, sampler)),
            ..fx
        };
        assert_eq!(declare(&mut graph, &env_only, env), Ok(3));
    });
}
