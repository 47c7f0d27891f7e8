//! Render graphs on lavapipe, with validation and synchronization validation: every
//! access type the graph derives barriers for, checked by the pixels it produces.

#![forbid(unsafe_code)]

use engine::commands::{Bind, RenderCommands};
use engine::descriptors::{DescriptorSetLayout, Sampler};
use engine::executor::{execute, Graph};
use engine::graph::{
    AccessType, ClearValue, CompileOptions, ImageDesc as GDesc, ImageHandle, ResourceState,
    ShaderStage, SubresourceRange,
};
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::resources::{Buffer, Image};
use engine::{readback, vk, Context};
use integration::fixtures::{invert_pipeline, nearest_sampler, CheckerPush, FlatPush, FLAT_STAGES};
use integration::with_validated_context;

fn host_readable(ctx: &Context, name: &str, size: u64) -> Buffer {
    readback::host_buffer(ctx, name, size, vk::BufferUsageFlags::TRANSFER_DST).unwrap()
}

const N: u32 = 64;
const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;
const RED: [f32; 4] = [1.0, 0.0, 0.0, 1.0];
const BLUE: [f32; 4] = [0.0, 0.0, 1.0, 1.0];

/// Adds a pass `name` drawing the red/blue checkerboard of 8-pixel cells into `target`.
fn add_checker_pass<'cb>(
    g: &mut Graph<'cb>,
    name: &str,
    checker: &'cb Pipeline,
    target: ImageHandle,
    clear: Option<ClearValue>,
) -> ImageHandle {
    let mut pass = g.add_pass(name);
    let h = pass.color_attachment(target, clear).unwrap();
    pass.render(move |cmd| {
        let push = CheckerPush::new(RED, BLUE, 8.0);
        cmd.bind_graphics_pipeline(checker);
        cmd.push_constants(checker, vk::ShaderStageFlags::FRAGMENT, 0, &push)?;
        cmd.draw(3, 1, 0, 0);
        Ok(())
    });
    h
}

/// Draws one triangle with a `flat.vert`/`flat.frag` pipeline.
fn draw_flat(cmd: &mut RenderCommands<'_>, pipe: &Pipeline, push: &FlatPush) -> engine::Result<()> {
    cmd.bind_graphics_pipeline(pipe);
    cmd.push_constants(pipe, FLAT_STAGES, 0, push)?;
    cmd.draw(3, 1, 0, 0);
    Ok(())
}

/// Draws a full-screen triangle with `pipe`, sampling the graph image `src` through a
/// set of `layout` that the renderer builds for this frame.
fn draw_sampling(
    cmd: &mut RenderCommands<'_>,
    pipe: &Pipeline,
    layout: &DescriptorSetLayout,
    src: ImageHandle,
    sampler: &Sampler,
) -> engine::Result<()> {
    cmd.bind_graphics_pipeline(pipe);
    cmd.bind_resources(pipe, 0, layout, &[Bind::Sampled(0, src, sampler)])?;
    cmd.draw(3, 1, 0, 0);
    Ok(())
}

fn push_range<T>(stages: vk::ShaderStageFlags) -> Vec<vk::PushConstantRange> {
    vec![vk::PushConstantRange::default()
        .stage_flags(stages)
        .size(std::mem::size_of::<T>() as u32)]
}

fn target(ctx: &Context, name: &str, format: vk::Format, samples: vk::SampleCountFlags) -> Image {
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    Image::new(ctx, name, GDesc::new(format, N, N).samples(samples), usage).unwrap()
}

fn px(data: &[u8], x: u32, y: u32) -> [u8; 4] {
    let i = ((y * N + x) * 4) as usize;
    [data[i], data[i + 1], data[i + 2], data[i + 3]]
}

struct Pipelines {
    checker: Pipeline,
    invert: Pipeline,
    invert_set_layout: DescriptorSetLayout,
}

fn pipelines(ctx: &Context, sampler: &Sampler) -> Pipelines {
    let fullscreen = probekit::shaders::FULLSCREEN_VERT.words();
    let checker_fs = integration::shaders::CHECKER_FRAG.words();
    let mut d = GraphicsPipelineDesc::new("checker", &fullscreen, Some(&checker_fs), UNORM);
    d.push_constants = push_range::<CheckerPush>(vk::ShaderStageFlags::FRAGMENT);
    let checker = Pipeline::graphics(ctx, &d).unwrap();
    // The set's layout is known up front; the renderer builds a set per frame from the
    // graph's view of the transient it samples.
    let _ = sampler;
    let (set, invert) = invert_pipeline(ctx, "invert", UNORM);
    Pipelines {
        checker,
        invert,
        invert_set_layout: set,
    }
}

#[test]
fn sampled_msaa_compute_transfer_and_depth_passes_produce_expected_pixels() {
    with_validated_context("graph-every-access", |ctx| {
        let sampler = nearest_sampler(ctx);
        let p = pipelines(ctx, &sampler);
        let flat_vs = integration::shaders::FLAT_VERT.words();
        let flat_fs = integration::shaders::FLAT_FRAG.words();
        let flat_stages = FLAT_STAGES;
        let mut d = GraphicsPipelineDesc::new("flat msaa", &flat_vs, Some(&flat_fs), UNORM);
        d.samples = vk::SampleCountFlags::TYPE_4;
        d.push_constants = push_range::<FlatPush>(flat_stages);
        let flat_msaa = Pipeline::graphics(ctx, &d).unwrap();
        let mut d = GraphicsPipelineDesc::new("depth only", &flat_vs, None, vk::Format::UNDEFINED);
        d.depth_format = Some(vk::Format::D32_SFLOAT);
        d.depth = Some(DepthState::default());
        d.push_constants = push_range::<FlatPush>(flat_stages);
        let depth_only = Pipeline::graphics(ctx, &d).unwrap();
        let mut d = GraphicsPipelineDesc::new("depth tested", &flat_vs, Some(&flat_fs), UNORM);
        d.depth_format = Some(vk::Format::D32_SFLOAT);
        d.depth = Some(DepthState {
            write: false,
            ..DepthState::default()
        });
        d.push_constants = push_range::<FlatPush>(flat_stages);
        let depth_tested = Pipeline::graphics(ctx, &d).unwrap();
        let compute_set = DescriptorSetLayout::new(
            ctx,
            "copy set",
            vk::ShaderStageFlags::COMPUTE,
            &[
                (0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
                (1, vk::DescriptorType::STORAGE_BUFFER),
            ],
        )
        .unwrap();
        let copy_cs = integration::shaders::SAMPLE_TO_BUFFER_COMP.words();
        let compute =
            Pipeline::compute(ctx, "sample to buffer", &copy_cs, &[compute_set.raw], &[]).unwrap();

        let inverted = target(ctx, "inverted", UNORM, vk::SampleCountFlags::TYPE_1);
        let resolved = target(ctx, "resolved", UNORM, vk::SampleCountFlags::TYPE_1);
        let depth_out = target(
            ctx,
            "depth-tested colour",
            UNORM,
            vk::SampleCountFlags::TYPE_1,
        );
        let texels = host_readable(ctx, "texels (host)", u64::from(N * N * 4));

        let mut g = Graph::new();
        let (undefined, transfer_src) = (ResourceState::UNDEFINED, ResourceState::TRANSFER_SRC);
        let gd = GDesc::new(UNORM, N, N);
        let inverted_h = g.import_image_to("inverted", &inverted, undefined, transfer_src);
        let resolved_h = g.import_image_to("resolved", &resolved, undefined, transfer_src);
        let depth_out_h = g.import_image_to("depth-tested", &depth_out, undefined, transfer_src);
        let texels_h = g.import_buffer("texels", &texels, undefined);
        let pattern = g.create_image("pattern", gd);
        let msaa = g.create_image("msaa", gd.samples(vk::SampleCountFlags::TYPE_4));
        let depth = g.create_image("depth", GDesc::new(vk::Format::D32_SFLOAT, N, N));
        let scratch = g.create_buffer("scratch texels", u64::from(N * N * 4));

        // A: checkerboard into a transient (colour attachment write).
        let pattern = add_checker_pass(
            &mut g,
            "A pattern",
            &p.checker,
            pattern,
            Some(ClearValue::Color([0.0; 4])),
        );
        // B: samples A in the fragment shader, writes the complement (sampled read).
        {
            let mut pass = g.add_pass("B invert");
            pass.read(pattern, AccessType::Sampled(ShaderStage::Fragment))
                .unwrap();
            pass.color_attachment(inverted_h, None).unwrap();
            let (set, sampler, invert) = (&p.invert_set_layout, &sampler, &p.invert);
            pass.render(move |cmd| draw_sampling(cmd, invert, set, pattern, sampler));
        }
        // C: 4x MSAA triangle resolved into an imported image (resolve destination).
        {
            let mut pass = g.add_pass("C msaa");
            let m = pass
                .color_attachment(msaa, Some(ClearValue::Color([0.0, 0.0, 0.0, 1.0])))
                .unwrap();
            pass.resolve(m, resolved_h).unwrap();
            let pipe = &flat_msaa;
            pass.render(move |cmd| {
                // Covers x > 32.5 px: in pixel 32, samples 1 and 3 (x offsets 0.875, 0.625)
                // lie right of the edge and samples 0 and 2 (0.375, 0.125) left of it.
                let e = (32.5 / N as f32) * 2.0 - 1.0;
                let push = FlatPush {
                    positions: [
                        [e, -3.0, 0.0, 0.0],
                        [e, 3.0, 0.0, 0.0],
                        [3.0, 0.0, 0.0, 0.0],
                    ],
                    color: [1.0; 4],
                };
                draw_flat(cmd, pipe, &push)
            });
        }
        // D: compute samples A and writes a transient storage buffer.
        let scratch = {
            let mut pass = g.add_pass("D compute");
            pass.read(pattern, AccessType::Sampled(ShaderStage::Compute))
                .unwrap();
            let out = pass
                .write_buffer(scratch, AccessType::StorageWrite(ShaderStage::Compute))
                .unwrap();
            let (set, sampler, pipe) = (&compute_set, &sampler, &compute);
            pass.record(move |cmd| {
                cmd.bind_compute_pipeline(pipe);
                let binds = [
                    Bind::Sampled(0, pattern, sampler),
                    Bind::StorageBuffer(1, out),
                ];
                cmd.bind_resources(pipe, 0, set, &binds)?;
                cmd.dispatch(N / 8, N / 8, 1)
            });
            out
        };
        // E: transfer the storage buffer to the host-visible import (transfer src and dst).
        {
            let mut pass = g.add_pass("E copy");
            pass.read_buffer(scratch, AccessType::TransferSrc).unwrap();
            let dst = pass
                .write_buffer(texels_h, AccessType::TransferDst)
                .unwrap();
            pass.record(move |cmd| {
                cmd.copy_buffer(scratch.into(), dst.into(), u64::from(N * N * 4))
            });
        }
        // F: depth-only pass (depth attachment write), G: depth-tested colour (depth read).
        let depth = {
            let mut pass = g.add_pass("F depth");
            let h = pass
                .depth_attachment(depth, Some(ClearValue::depth(1.0)))
                .unwrap();
            let pipe = &depth_only;
            pass.render(move |cmd| {
                // A triangle at z = 0.5 over the centre.
                let push = FlatPush {
                    positions: [
                        [-0.5, -0.5, 0.5, 0.0],
                        [0.5, -0.5, 0.5, 0.0],
                        [0.0, 0.5, 0.5, 0.0],
                    ],
                    color: [0.0; 4],
                };
                draw_flat(cmd, pipe, &push)
            });
            h
        };
        {
            let mut pass = g.add_pass("G depth tested");
            pass.depth_read(depth).unwrap();
            pass.color_attachment(depth_out_h, Some(ClearValue::Color([0.0, 0.0, 0.0, 1.0])))
                .unwrap();
            let pipe = &depth_tested;
            pass.render(move |cmd| {
                // A full-screen triangle at z = 0.75, green.
                let push = FlatPush::fullscreen(0.75, [0.0, 1.0, 0.0, 1.0]);
                draw_flat(cmd, pipe, &push)
            });
        }
        // A pass whose output nobody reads: must be culled, never recorded.
        {
            let unused = g.create_image("unused", gd);
            let mut pass = g.add_pass("unused");
            pass.color_attachment(unused, Some(ClearValue::Color([0.0; 4])))
                .unwrap();
            pass.render(|_| panic!("a culled pass must not be recorded"));
        }

        let report = execute(ctx, g, CompileOptions::default()).unwrap();
        assert_eq!(
            report.compiled.schedule_names(),
            [
                "A pattern",
                "B invert",
                "C msaa",
                "D compute",
                "E copy",
                "F depth",
                "G depth tested"
            ]
        );
        assert_eq!(report.timings.len(), 7);
        assert!(
            report
                .timings
                .iter()
                .all(|t| t.gpu_ms.is_some_and(|g| g >= 0.0)),
            "{:?}",
            report.timings
        );

        // B: complement of the checkerboard: red -> cyan, blue -> yellow.
        let inv =
            readback::read_image(ctx, &inverted, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        assert_eq!(px(&inv, 0, 0), [0, 255, 255, 255]);
        assert_eq!(px(&inv, 8, 0), [255, 255, 0, 255]);
        assert_eq!(px(&inv, 9, 9), [0, 255, 255, 255]);
        // C: right of the edge white, left black, the edge column half covered (2 of 4 samples).
        let res =
            readback::read_image(ctx, &resolved, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        assert_eq!(px(&res, 40, 32), [255, 255, 255, 255]);
        assert_eq!(px(&res, 20, 32), [0, 0, 0, 255]);
        let edge = px(&res, 32, 32)[0];
        assert!(
            (126..=129).contains(&edge),
            "edge pixel resolves 2 of 4 samples: {edge}"
        );
        // D + E: texels of the checkerboard as packed RGBA8 (little-endian ABGR words).
        let t = texels.mapped().unwrap();
        assert_eq!(&t[0..4], &[255, 0, 0, 255]);
        assert_eq!(&t[8 * 4..8 * 4 + 4], &[0, 0, 255, 255]);
        // F + G: green only where the depth triangle did not write (depth 1.0 > 0.75).
        let dt = readback::read_image(ctx, &depth_out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0)
            .unwrap();
        assert_eq!(px(&dt, 32, 32), [0, 0, 0, 255], "behind the depth triangle");
        assert_eq!(px(&dt, 2, 2), [0, 255, 0, 255], "outside it");
        assert!(report
            .compiled
            .culled
            .iter()
            .any(|&c| report.compiled.passes[c.0 as usize].name == "unused"));
    });
}

#[test]
fn cube_faces_written_one_layer_per_pass() {
    with_validated_context("graph-cube-faces", |ctx| {
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::SAMPLED;
        let cube = Image::new(ctx, "cube", GDesc::cube(UNORM, 16), usage).unwrap();
        let mut g = Graph::new();
        let mut h = g.import_image_to(
            "cube",
            &cube,
            ResourceState::UNDEFINED,
            ResourceState::TRANSFER_SRC,
        );
        let colour = |face: u32| [face as f32 / 5.0, 1.0 - face as f32 / 5.0, 0.5, 1.0];
        for face in 0..6 {
            let mut pass = g.add_pass(&format!("face {face}"));
            h = pass
                .color_attachment_range(
                    h,
                    SubresourceRange::single(0, face),
                    Some(ClearValue::Color(colour(face))),
                )
                .unwrap();
        }
        let report = execute(ctx, g, CompileOptions::default()).unwrap();
        for (i, sp) in report.compiled.schedule.iter().enumerate() {
            // Each face's pass transitions exactly its own layer, and nothing else.
            assert_eq!(sp.barriers.images.len(), 1, "face {i}: {:?}", sp.barriers);
            assert_eq!(sp.barriers.images[0].range.base_layer, i as u32);
        }
        for face in 0..6u32 {
            let data =
                readback::read_image(ctx, &cube, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, face)
                    .unwrap();
            let want = colour(face).map(|c| (c * 255.0).round() as u8);
            assert_eq!(&data[0..4], &want, "face {face}");
            assert_eq!(&data[data.len() - 4..], &want, "face {face}");
        }
    });
}

#[test]
fn aliased_chain_renders_correctly_in_less_memory() {
    with_validated_context("graph-aliasing", |ctx| {
        let sampler = nearest_sampler(ctx);
        let p = pipelines(ctx, &sampler);
        // One layout; each inverting pass gets its own set for the frame.
        let (layout, invert) = invert_pipeline(ctx, "invert chain", UNORM);
        let out = target(ctx, "chain out", UNORM, vk::SampleCountFlags::TYPE_1);
        let gd = GDesc::new(UNORM, N, N);
        let mut g = Graph::new();
        let out_h = g.import_image_to(
            "out",
            &out,
            ResourceState::UNDEFINED,
            ResourceState::TRANSFER_SRC,
        );
        let mut prev = {
            let t = g.create_image("t0", gd);
            add_checker_pass(
                &mut g,
                "checker",
                &p.checker,
                t,
                Some(ClearValue::Color([0.0; 4])),
            )
        };
        for i in 0..4 {
            let dst = if i == 3 {
                out_h
            } else {
                g.create_image(&format!("t{}", i + 1), gd)
            };
            let mut pass = g.add_pass(&format!("invert {i}"));
            pass.read(prev, AccessType::Sampled(ShaderStage::Fragment))
                .unwrap();
            let next = pass.color_attachment(dst, None).unwrap();
            let (src, invert, sampler, layout) = (prev, &invert, &sampler, &layout);
            pass.render(move |cmd| draw_sampling(cmd, invert, layout, src, sampler));
            prev = next;
        }
        let report = execute(ctx, g, CompileOptions::default()).unwrap();
        let m = &report.compiled.memory;
        // Four same-size transients, each read only by the next pass: two live at a time.
        assert_eq!(m.aliased_bytes * 2, m.unaliased_bytes, "{m:?}");
        // Four inversions give back the checkerboard exactly.
        let data =
            readback::read_image(ctx, &out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        assert_eq!(px(&data, 0, 0), [255, 0, 0, 255]);
        assert_eq!(px(&data, 8, 0), [0, 0, 255, 255]);
        assert_eq!(px(&data, 63, 63), [255, 0, 0, 255]);
    });
}

#[test]
fn full_barrier_debug_mode_also_validates_clean() {
    with_validated_context("graph-full-barriers", |ctx| {
        let sampler = nearest_sampler(ctx);
        let p = pipelines(ctx, &sampler);
        let out = target(ctx, "out", UNORM, vk::SampleCountFlags::TYPE_1);
        let gd = GDesc::new(UNORM, N, N);
        let mut g = Graph::new();
        let out_h = g.import_image_to(
            "out",
            &out,
            ResourceState::UNDEFINED,
            ResourceState::TRANSFER_SRC,
        );
        let t = g.create_image("pattern", gd);
        let t = add_checker_pass(&mut g, "checker", &p.checker, t, None);
        {
            let mut pass = g.add_pass("invert");
            pass.read(t, AccessType::Sampled(ShaderStage::Fragment))
                .unwrap();
            pass.color_attachment(out_h, None).unwrap();
            let (set, invert, sampler) = (&p.invert_set_layout, &p.invert, &sampler);
            pass.render(move |cmd| draw_sampling(cmd, invert, set, t, sampler));
        }
        let report = execute(
            ctx,
            g,
            CompileOptions {
                full_barriers: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            report
                .compiled
                .schedule
                .iter()
                .skip(1)
                .all(|sp| !sp.barriers.memory.is_empty()),
            "{}",
            report.compiled.barrier_dump()
        );
        let data =
            readback::read_image(ctx, &out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        assert_eq!(px(&data, 0, 0), [0, 255, 255, 255]);
    });
}

#[test]
fn device_capabilities_are_checked_at_compile_time() {
    with_validated_context("graph-device-caps", |ctx| {
        // lavapipe supports 1 and 4 samples: 8 must be refused, naming pass and resource.
        let out = target(ctx, "out", UNORM, vk::SampleCountFlags::TYPE_1);
        let mut g = Graph::new();
        let out_h = g.import_image("out", &out, ResourceState::UNDEFINED);
        let m = g.create_image(
            "msaa8",
            GDesc::new(UNORM, N, N).samples(vk::SampleCountFlags::TYPE_8),
        );
        {
            let mut pass = g.add_pass("eight samples");
            let m = pass
                .color_attachment(m, Some(ClearValue::Color([0.0; 4])))
                .unwrap();
            pass.resolve(m, out_h).unwrap();
        }
        let err = execute(ctx, g, CompileOptions::default()).expect_err("8x must fail");
        let text = err.to_string();
        assert!(
            matches!(
                err,
                engine::EngineError::Graph(
                    engine::graph::GraphError::UnsupportedSampleCount { .. }
                )
            ),
            "{text}"
        );
        assert!(
            text.contains("eight samples") && text.contains("msaa8"),
            "{text}"
        );

        // D32_SFLOAT cannot be a colour attachment on this device.
        let mut g = Graph::new();
        let d = g.create_image("depth as colour", GDesc::new(vk::Format::D32_SFLOAT, N, N));
        {
            let mut pass = g.add_pass("wrong use");
            pass.color_attachment(d, Some(ClearValue::Color([0.0; 4])))
                .unwrap();
            pass.side_effect();
        }
        let err = execute(ctx, g, CompileOptions::default()).expect_err("must fail");
        assert!(
            matches!(
                err,
                engine::EngineError::Graph(engine::graph::GraphError::UnsupportedFormat { .. })
            ),
            "{err}"
        );
        assert!(
            err.to_string().contains("wrong use") && err.to_string().contains("depth as colour"),
            "{err}"
        );
    });
}

#[test]
fn combined_depth_stencil_attachment_validates_clean() {
    with_validated_context("graph-depth-stencil", |ctx| {
        let flat_vs = integration::shaders::FLAT_VERT.words();
        let flat_fs = integration::shaders::FLAT_FRAG.words();
        let mut d = GraphicsPipelineDesc::new("flat ds", &flat_vs, Some(&flat_fs), UNORM);
        d.depth_format = Some(vk::Format::D32_SFLOAT_S8_UINT);
        d.depth = Some(DepthState::default());
        d.push_constants = push_range::<FlatPush>(FLAT_STAGES);
        let pipe = Pipeline::graphics(ctx, &d).unwrap();
        let out = target(ctx, "out", UNORM, vk::SampleCountFlags::TYPE_1);
        let mut g = Graph::new();
        let out_h = g.import_image_to(
            "out",
            &out,
            ResourceState::UNDEFINED,
            ResourceState::TRANSFER_SRC,
        );
        let ds = g.create_image(
            "depth-stencil",
            GDesc::new(vk::Format::D32_SFLOAT_S8_UINT, N, N),
        );
        {
            let mut pass = g.add_pass("draw");
            pass.color_attachment(out_h, Some(ClearValue::Color([0.0, 0.0, 0.0, 1.0])))
                .unwrap();
            pass.depth_attachment(ds, Some(ClearValue::depth(1.0)))
                .unwrap();
            let pipe = &pipe;
            pass.render(move |cmd| {
                let push = FlatPush::fullscreen(0.5, [1.0, 0.0, 1.0, 1.0]);
                draw_flat(cmd, pipe, &push)
            });
        }
        execute(ctx, g, CompileOptions::default()).unwrap();
        let data =
            readback::read_image(ctx, &out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        assert_eq!(px(&data, 10, 10), [255, 0, 255, 255]);
    });
}
