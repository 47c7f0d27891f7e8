//! Graph features the shadow and cube-map techniques need, on lavapipe with validation and
//! synchronization validation: depth rendered into one layer of a cube, a 4x depth
//! attachment resolved into a single-sample image, a blend state per colour attachment,
//! and a depth-stencil image sampled through its depth aspect.

#![forbid(unsafe_code)]

use engine::commands::{Bind, RenderCommands};
use engine::executor::{execute, Graph};
use engine::graph::{
    AccessType, ClearValue, CompileOptions, ImageDesc as GDesc, ResourceState, ShaderStage,
    SubresourceRange,
};
use engine::pipeline::{Blend, DepthState, GraphicsPipelineDesc, Pipeline};
use engine::resources::Image;
use engine::{readback, vk, Context};
use integration::fixtures::{invert_pipeline, nearest_sampler, FlatPush, FLAT_STAGES};
use integration::with_validated_context;

const N: u32 = 32;
const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;
const D32: vk::Format = vk::Format::D32_SFLOAT;

/// A triangle covering the left half of the target (x < 0 in clip space) at depth `z`.
fn left_half(z: f32, color: [f32; 4]) -> FlatPush {
    FlatPush {
        positions: [
            [-5.0, -3.0, z, 1.0],
            [0.0, -3.0, z, 1.0],
            [0.0, 5.0, z, 1.0],
        ],
        color,
    }
}

fn flat_pipeline(
    ctx: &Context,
    name: &str,
    fs: Option<&[u32]>,
    colors: Vec<vk::Format>,
    samples: vk::SampleCountFlags,
) -> GraphicsPipelineDesc<'static> {
    let vs: &'static [u32] = Box::leak(integration::shaders::FLAT_VERT.words().into_boxed_slice());
    let fs: Option<&'static [u32]> = fs.map(|f| &*Box::leak(f.to_vec().into_boxed_slice()));
    let name: &'static str = Box::leak(name.to_owned().into_boxed_str());
    let mut d = GraphicsPipelineDesc::new(name, vs, fs, vk::Format::UNDEFINED);
    d.color_formats = colors;
    d.samples = samples;
    d.push_constants = vec![vk::PushConstantRange::default()
        .stage_flags(FLAT_STAGES)
        .size(std::mem::size_of::<FlatPush>() as u32)];
    let _ = ctx;
    d
}

fn draw(cmd: &mut RenderCommands<'_>, pipe: &Pipeline, push: &FlatPush) -> engine::Result<()> {
    cmd.bind_graphics_pipeline(pipe);
    cmd.push_constants(pipe, FLAT_STAGES, 0, push)?;
    cmd.draw(3, 1, 0, 0);
    Ok(())
}

fn depth_at(data: &[u8], x: u32, y: u32) -> f32 {
    let i = ((y * N + x) * 4) as usize;
    f32::from_le_bytes(data[i..i + 4].try_into().unwrap())
}

#[test]
fn depth_renders_into_one_cube_layer_and_resolves_from_4x() {
    with_validated_context("graph-depth-features", |ctx| {
        let mut d = flat_pipeline(ctx, "depth 1x", None, vec![], vk::SampleCountFlags::TYPE_1);
        d.depth_format = Some(D32);
        d.depth = Some(DepthState::default());
        let depth_1x = Pipeline::graphics(ctx, &d).unwrap();
        d.name = "depth 4x";
        d.samples = vk::SampleCountFlags::TYPE_4;
        let depth_4x = Pipeline::graphics(ctx, &d).unwrap();

        let usage =
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let cube = Image::new(ctx, "depth cube", GDesc::cube(D32, N), usage).unwrap();
        let resolved = Image::new(ctx, "resolved depth", GDesc::new(D32, N, N), usage).unwrap();

        let mut g = Graph::new();
        let (undefined, src) = (ResourceState::UNDEFINED, ResourceState::TRANSFER_SRC);
        let cube_h = g.import_image_to("depth cube", &cube, undefined, src);
        let resolved_h = g.import_image_to("resolved depth", &resolved, undefined, src);
        let clear = Some(ClearValue::depth(1.0));
        // Every face cleared to 1.0; face 3 also gets the half-screen triangle at 0.25.
        let mut h = cube_h;
        for face in 0..6 {
            let mut p = g.add_pass(&format!("face {face}"));
            h = p
                .depth_attachment_range(h, SubresourceRange::single(0, face), clear)
                .unwrap();
            if face == 3 {
                let pipe = &depth_1x;
                p.render(move |cmd| draw(cmd, pipe, &left_half(0.25, [0.0; 4])));
            }
        }
        // 4x depth, resolved with SAMPLE_ZERO.
        let msaa = g.create_image(
            "msaa depth",
            GDesc::new(D32, N, N).samples(vk::SampleCountFlags::TYPE_4),
        );
        {
            let mut p = g.add_pass("msaa depth");
            let m = p.depth_attachment(msaa, clear).unwrap();
            p.resolve_depth(m, resolved_h, vk::ResolveModeFlags::SAMPLE_ZERO)
                .unwrap();
            let pipe = &depth_4x;
            p.render(move |cmd| draw(cmd, pipe, &left_half(0.5, [0.0; 4])));
        }
        let report = execute(ctx, g, CompileOptions::default()).unwrap();
        // Each face pass transitions only its own layer.
        for sp in report.compiled.schedule.iter().take(6) {
            assert_eq!(sp.barriers.images.len(), 1, "{:?}", sp.barriers);
        }
        let layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        let face3 = readback::read_image(ctx, &cube, layout, 3).unwrap();
        assert_eq!(depth_at(&face3, 4, 16), 0.25, "face 3, left: the triangle");
        assert_eq!(depth_at(&face3, 28, 16), 1.0, "face 3, right: the clear");
        let face2 = readback::read_image(ctx, &cube, layout, 2).unwrap();
        assert_eq!(depth_at(&face2, 4, 16), 1.0, "face 2 has no triangle");
        let r = readback::read_image(ctx, &resolved, layout, 0).unwrap();
        assert_eq!(depth_at(&r, 4, 16), 0.5, "resolved, left");
        assert_eq!(depth_at(&r, 28, 16), 1.0, "resolved, right");
    });
}

#[test]
fn each_colour_attachment_blends_its_own_way() {
    with_validated_context("graph-blend-per-attachment", |ctx| {
        let fs = integration::shaders::FLAT2_FRAG.words();
        let mut d = flat_pipeline(
            ctx,
            "two outputs",
            Some(&fs),
            vec![UNORM, UNORM],
            vk::SampleCountFlags::TYPE_1,
        );
        d.attachment_blends = vec![Blend::Off, Blend::Additive];
        let pipe = Pipeline::graphics(ctx, &d).unwrap();
        // A mismatched count is an error naming the pipeline, not a crash.
        d.attachment_blends = vec![Blend::Off];
        let err = Pipeline::graphics(ctx, &d).err().expect("must fail");
        assert!(err.to_string().contains("two outputs"), "{err}");

        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let a = Image::new(ctx, "a", GDesc::new(UNORM, N, N), usage).unwrap();
        let b = Image::new(ctx, "b", GDesc::new(UNORM, N, N), usage).unwrap();
        let mut g = Graph::new();
        let (undefined, src) = (ResourceState::UNDEFINED, ResourceState::TRANSFER_SRC);
        let ah = g.import_image_to("a", &a, undefined, src);
        let bh = g.import_image_to("b", &b, undefined, src);
        let mut p = g.add_pass("two attachments");
        // Per-attachment clear values too.
        p.color_attachment(ah, Some(ClearValue::Color([0.25, 0.0, 0.0, 1.0])))
            .unwrap();
        p.color_attachment(bh, Some(ClearValue::Color([0.25, 0.5, 0.0, 0.0])))
            .unwrap();
        let pipe = &pipe;
        p.render(move |cmd| draw(cmd, pipe, &left_half(0.0, [0.5, 0.25, 0.0, 0.5])));
        execute(ctx, g, CompileOptions::default()).unwrap();
        let layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        let (da, db) = (
            readback::read_image(ctx, &a, layout, 0).unwrap(),
            readback::read_image(ctx, &b, layout, 0).unwrap(),
        );
        let px = |d: &[u8], x: u32| {
            let i = ((16 * N + x) * 4) as usize;
            [d[i], d[i + 1], d[i + 2], d[i + 3]]
        };
        assert_eq!(px(&da, 4), [128, 64, 0, 128], "a: blending off, the colour");
        // lavapipe blends unorm8 targets in 8 bits: 64 + 128 (not round(0.75 * 255) = 191).
        assert_eq!(
            px(&db, 4),
            [192, 192, 0, 128],
            "b: additive, clear + colour"
        );
        assert_eq!(px(&da, 28), [64, 0, 0, 255], "a: its clear value");
        assert_eq!(px(&db, 28), [64, 128, 0, 0], "b: its clear value");
    });
}

#[test]
fn a_depth_stencil_image_is_sampled_through_its_depth_aspect() {
    with_validated_context("graph-sample-depth-stencil", |ctx| {
        const DS: vk::Format = vk::Format::D32_SFLOAT_S8_UINT;
        let mut d = flat_pipeline(ctx, "depth", None, vec![], vk::SampleCountFlags::TYPE_1);
        d.depth_format = Some(DS);
        d.depth = Some(DepthState::default());
        let depth = Pipeline::graphics(ctx, &d).unwrap();
        let (layout, show) = invert_pipeline(ctx, "show depth", UNORM);
        let sampler = nearest_sampler(ctx);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let out = Image::new(ctx, "out", GDesc::new(UNORM, N, N), usage).unwrap();

        let mut g = Graph::new();
        let out_h = g.import_image_to(
            "out",
            &out,
            ResourceState::UNDEFINED,
            ResourceState::TRANSFER_SRC,
        );
        let ds = g.create_image("depth-stencil", GDesc::new(DS, N, N));
        let ds = {
            let mut p = g.add_pass("depth");
            let h = p
                .depth_attachment(ds, Some(ClearValue::depth(1.0)))
                .unwrap();
            let pipe = &depth;
            p.render(move |cmd| draw(cmd, pipe, &left_half(0.25, [0.0; 4])));
            h
        };
        let mut p = g.add_pass("show");
        p.read(ds, AccessType::Sampled(ShaderStage::Fragment))
            .unwrap();
        p.color_attachment(out_h, None).unwrap();
        let (pipe, layout, sampler) = (&show, &layout, &sampler);
        p.render(move |cmd| {
            cmd.bind_graphics_pipeline(pipe);
            cmd.bind_resources(pipe, 0, layout, &[Bind::Sampled(0, ds, sampler)])?;
            cmd.draw(3, 1, 0, 0);
            Ok(())
        });
        execute(ctx, g, CompileOptions::default()).unwrap();
        // invert.frag writes 1 - texel: depth 0.25 -> 0.75 -> 191 in red; depth 1 -> 0.
        let data =
            readback::read_image(ctx, &out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        let red = |x: u32| data[((16 * N + x) * 4) as usize];
        assert_eq!(red(4), 191, "sampled depth 0.25, inverted");
        assert_eq!(red(28), 0, "sampled depth 1.0, inverted");
    });
}

#[test]
fn a_sampled_cube_gets_a_cube_view() {
    with_validated_context("graph-sample-cube", |ctx| {
        let layout = engine::descriptors::DescriptorSetLayout::new(
            ctx,
            "cube probe set",
            vk::ShaderStageFlags::FRAGMENT,
            &[(0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER)],
        )
        .unwrap();
        let vs = probekit::shaders::FULLSCREEN_VERT.words();
        let fs = integration::shaders::CUBE_PROBE_FRAG.words();
        let mut d = GraphicsPipelineDesc::new("cube probe", &vs, Some(&fs), UNORM);
        d.set_layouts = vec![layout.raw];
        let probe = Pipeline::graphics(ctx, &d).unwrap();
        let sampler = nearest_sampler(ctx);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let out = Image::new(ctx, "probe", GDesc::new(UNORM, 6, 1), usage).unwrap();

        let colour = |face: u32| [face as f32 / 5.0, 1.0 - face as f32 / 5.0, 0.25, 1.0];
        let mut g = Graph::new();
        let out_h = g.import_image_to(
            "probe",
            &out,
            ResourceState::UNDEFINED,
            ResourceState::TRANSFER_SRC,
        );
        // A transient cube, one clear pass per face.
        let mut cube = g.create_image("cube", GDesc::cube(UNORM, 8));
        for face in 0..6 {
            let mut p = g.add_pass(&format!("face {face}"));
            cube = p
                .color_attachment_range(
                    cube,
                    SubresourceRange::single(0, face),
                    Some(ClearValue::Color(colour(face))),
                )
                .unwrap();
        }
        let mut p = g.add_pass("probe");
        p.read(cube, AccessType::Sampled(ShaderStage::Fragment))
            .unwrap();
        p.color_attachment(out_h, None).unwrap();
        let (pipe, layout, sampler) = (&probe, &layout, &sampler);
        p.render(move |cmd| {
            cmd.bind_graphics_pipeline(pipe);
            cmd.bind_resources(pipe, 0, layout, &[Bind::Sampled(0, cube, sampler)])?;
            cmd.draw(3, 1, 0, 0);
            Ok(())
        });
        execute(ctx, g, CompileOptions::default()).unwrap();
        let data =
            readback::read_image(ctx, &out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        for face in 0..6u32 {
            let want = colour(face).map(|c| (c * 255.0).round() as u8);
            let i = face as usize * 4;
            assert_eq!(&data[i..i + 4], &want, "direction of face {face}");
        }
    });
}
