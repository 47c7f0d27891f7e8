//! The persistent executor on lavapipe, with validation and synchronization validation:
//! the compiled-graph cache, transient reuse across frames (no object created after the
//! third frame, counted by kind, and shown to catch a sampler, a pipeline, a fence, ...
//! made every frame), and the errors for bad declarations and undeclared handles.

#![forbid(unsafe_code)]

use engine::commands::Bind;
use engine::context::{format_kinds, Fence};
use engine::descriptors::{DescriptorSet, DescriptorSetLayout, Sampler};
use engine::executor::{execute, Graph};
use engine::graph::{
    AccessType, ClearValue, CompileOptions, GraphError, ImageDesc as GDesc, ResourceState,
    ShaderStage,
};
use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
use engine::renderer::{FrameSync, Renderer, RendererDesc};
use engine::resources::Image;
use engine::sync::Semaphore;
use engine::{readback, shaders, vk, Context, EngineError, ObjectCounts, ObjectKind};
use integration::fixtures::{invert_pipeline, nearest_sampler, CheckerPush};
use integration::with_validated_context;

const N: u32 = 32;
const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;

struct Fixture {
    sampler: Sampler,
    layout: DescriptorSetLayout,
    fill: Pipeline,
    invert: Pipeline,
}

fn fixture(ctx: &Context) -> Fixture {
    let sampler = nearest_sampler(ctx);
    let (layout, invert) = invert_pipeline(ctx, "invert", UNORM);
    let vs = probekit::shaders::FULLSCREEN_VERT.words();
    let checker = integration::shaders::CHECKER_FRAG.words();
    let mut d = GraphicsPipelineDesc::new("checker", &vs, Some(&checker), UNORM);
    d.push_constants = checker_push_ranges();
    let fill = Pipeline::graphics(ctx, &d).unwrap();
    Fixture {
        sampler,
        layout,
        fill,
        invert,
    }
}

fn output(ctx: &Context, usage: vk::ImageUsageFlags) -> Image {
    Image::new(ctx, "out", GDesc::new(UNORM, N, N), usage).unwrap()
}

/// A checkerboard into a transient, sampled and inverted into `out`; `first` says whether
/// `out` holds nothing yet or the previous frame's result.
fn frame<'a>(f: &'a Fixture, out: &'a Image, first: bool) -> Graph<'a> {
    frame_with(f, &f.fill, &f.sampler, out, first)
}

/// [`frame`] drawing the checkerboard with `fill` and sampling it with `sampler`.
fn frame_with<'a>(
    f: &'a Fixture,
    fill: &'a Pipeline,
    sampler: &'a Sampler,
    out: &'a Image,
    first: bool,
) -> Graph<'a> {
    let mut g = Graph::new();
    let initial = if first {
        ResourceState::UNDEFINED
    } else {
        ResourceState::TRANSFER_SRC
    };
    let out_h = g.import_image_to("out", out, initial, ResourceState::TRANSFER_SRC);
    let t = g.create_image("pattern", GDesc::new(UNORM, N, N));
    let t = {
        let mut p = g.add_pass("pattern");
        let t = p
            .color_attachment(t, Some(ClearValue::Color([0.0; 4])))
            .unwrap();
        let pipe = fill;
        p.render(move |cmd| {
            let push = CheckerPush {
                a: [1.0, 0.0, 0.0, 1.0],
                b: [0.0, 0.0, 1.0, 1.0],
                cell: 8.0,
                _pad: [0.0; 3],
            };
            cmd.bind_graphics_pipeline(pipe);
            cmd.push_constants(pipe, vk::ShaderStageFlags::FRAGMENT, 0, &push)?;
            cmd.draw(3, 1, 0, 0);
            Ok(())
        });
        t
    };
    let mut p = g.add_pass("invert");
    p.read(t, AccessType::Sampled(ShaderStage::Fragment))
        .unwrap();
    p.color_attachment(out_h, None).unwrap();
    let (pipe, layout) = (&f.invert, &f.layout);
    p.render(move |cmd| {
        cmd.bind_graphics_pipeline(pipe);
        cmd.bind_resources(pipe, 0, layout, &[Bind::Sampled(0, t, sampler)])?;
        cmd.draw(3, 1, 0, 0);
        Ok(())
    });
    g
}

#[test]
fn frames_reuse_the_compiled_graph_and_transients_and_create_nothing_after_the_third() {
    with_validated_context("renderer-reuse", |ctx| {
        let f = fixture(ctx);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let out = output(ctx, usage);
        let without_renderer = ctx.object_counts();
        let mut r = Renderer::new(ctx, RendererDesc::default()).unwrap();
        let mut after_third = None;
        for i in 0..40 {
            if i == 3 {
                after_third = Some(ctx.object_counts());
            }
            r.render(ctx, frame(&f, &out, i == 0), &FrameSync::default())
                .unwrap();
        }
        let report = r.wait_idle().unwrap().unwrap();
        let (before, after) = (after_third.unwrap(), ctx.object_counts());
        let created = after.created_since(&before);
        println!("created after frame 3: {}", format_kinds(&created));
        assert_eq!(
            after.objects_created_since(&before),
            0,
            "objects created after frame 3: {}",
            format_kinds(&created)
        );
        // Every kind, descriptor sets too: the invert pass's one set per frame comes from
        // the slot's recycled pool (frames 3..40), and nothing else is made.
        assert_eq!(created, [(ObjectKind::DescriptorSet, 37)]);
        assert_eq!(after.bytes_allocated, before.bytes_allocated);
        let s = r.stats();
        // Frame 0 imports from UNDEFINED and frame 1 from TRANSFER_SRC: two structures,
        // compiled once each; the other 38 frames hit the cache.
        assert_eq!((s.frames, s.compile_misses, s.compile_hits), (40, 2, 38));
        // One transient set per (structure, slot): frame 0 in slot 0; frames 1.. reuse
        // one set per slot.
        assert_eq!(s.transient_sets_created, 3, "{s:?}");
        assert!(report.cache_hit);
        // The last frame's pixels: the inverted checkerboard.
        let data =
            readback::read_image(ctx, &out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0).unwrap();
        assert_eq!(&data[0..4], &[0, 255, 255, 255]);
        assert_eq!(&data[8 * 4..8 * 4 + 4], &[255, 255, 0, 255]);
        drop(r);
        // Everything the renderer made is gone with it, kind by kind (with_validated_context
        // checks that nothing at all is left once the fixture and the context are gone).
        let end = ctx.object_counts();
        assert!(end.objects_destroyed > without_renderer.objects_destroyed);
        assert_eq!(end.live_by_kind(), without_renderer.live_by_kind());
        assert!(end.live_of(ObjectKind::Pipeline) == 2 && end.live_of(ObjectKind::Sampler) == 1);
    });
}

/// One object made (and dropped) in every frame of a loop, the mistake the "nothing
/// created after frame 3" figure exists to catch.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    /// None: the clean loop.
    Clean,
    /// A sampler, which the frame samples with.
    Sampler,
    /// A graphics pipeline (layout, two shader modules), which the frame draws with.
    GraphicsPipeline,
    /// A compute pipeline (layout, one shader module).
    ComputePipeline,
    /// A fence.
    Fence,
    /// A command buffer from the context's pool, freed again.
    CommandBuffer,
    /// A binary semaphore.
    Semaphore,
    /// A descriptor set with its own layout and pool.
    DescriptorSet,
}

/// Frames in [`faulty_loop`]; frames 3.. are counted, as the samples count them.
const LOOP_FRAMES: u64 = 40;
const COUNTED: u64 = LOOP_FRAMES - 3;

/// Runs [`LOOP_FRAMES`] frames through the samples' frame loop
/// (`app::frames::FrameLoop`, what prints their `memory:` line) with `fault` made in
/// each, and returns what was created after frame 3, kind by kind, and the headline
/// count (every kind but descriptor sets).
fn faulty_loop(ctx: &Context, fault: Fault) -> (Vec<(ObjectKind, u64)>, u64) {
    let f = fixture(ctx);
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let out = output(ctx, usage);
    let args = app::frames::FrameArgs {
        frames: LOOP_FRAMES,
        bench: None,
        frames_in_flight: 2,
        no_timestamps: false,
    };
    let vs = probekit::shaders::FULLSCREEN_VERT.words();
    let checker = integration::shaders::CHECKER_FRAG.words();
    let compiler = shaders::ShaderCompiler::new(".").unwrap();
    let empty_cs = compiler
        .compile_source(
            "#version 450\nlayout(local_size_x = 1) in;\nvoid main() {}\n",
            std::path::Path::new("empty.comp"),
        )
        .unwrap();
    let mut r = Renderer::new(ctx, args.renderer_desc()).unwrap();
    let mut run = app::frames::FrameLoop::new(&args);
    while let Some(i) = run.next_frame(ctx) {
        let mut sampler = None;
        let mut fill = None;
        // Made this frame and dropped at its end (dropping waits for the frame).
        let mut other: Vec<Box<dyn std::any::Any>> = Vec::new();
        match fault {
            Fault::Clean => {}
            Fault::Sampler => sampler = Some(nearest_sampler(ctx)),
            Fault::GraphicsPipeline => {
                let mut d =
                    GraphicsPipelineDesc::new("checker (again)", &vs, Some(&checker), UNORM);
                d.push_constants = checker_push_ranges();
                fill = Some(Pipeline::graphics(ctx, &d).unwrap());
            }
            Fault::ComputePipeline => other.push(Box::new(
                Pipeline::compute(ctx, "empty", &empty_cs, &[], &[]).unwrap(),
            )),
            Fault::Fence => drop(Fence::new(ctx, "per-frame fence").unwrap()),
            Fault::CommandBuffer => {
                let cmd = ctx.allocate_command_buffer("per-frame commands").unwrap();
                ctx.free_command_buffer(cmd);
            }
            Fault::Semaphore => other.push(Box::new(Semaphore::new(ctx, "per-frame").unwrap())),
            Fault::DescriptorSet => other.push(Box::new(
                DescriptorSet::with_kinds(
                    ctx,
                    "per-frame set",
                    vk::ShaderStageFlags::FRAGMENT,
                    &[vk::DescriptorType::UNIFORM_BUFFER],
                )
                .unwrap(),
            )),
        }
        let graph = frame_with(
            &f,
            fill.as_ref().unwrap_or(&f.fill),
            sampler.as_ref().unwrap_or(&f.sampler),
            &out,
            i == 0,
        );
        run.render(ctx, &mut r, graph).unwrap();
    }
    run.finish(ctx, &mut r).unwrap();
    let at_3 = run.counts_at_frame_3().expect("counts at frame 3");
    let end = ctx.object_counts();
    (end.created_since(&at_3), end.objects_created_since(&at_3))
}

/// The checkerboard's push-constant range.
fn checker_push_ranges() -> Vec<vk::PushConstantRange> {
    vec![vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        .size(std::mem::size_of::<CheckerPush>() as u32)]
}

#[test]
fn an_object_made_every_frame_is_counted_after_frame_3_by_kind() {
    use ObjectKind as K;
    // The frame's own descriptor set (bind_resources, from the slot's recycled pool).
    let sets = (K::DescriptorSet, COUNTED);
    let cases: [(Fault, Vec<(ObjectKind, u64)>); 8] = [
        (Fault::Clean, vec![sets]),
        (Fault::Sampler, vec![(K::Sampler, COUNTED), sets]),
        (
            Fault::GraphicsPipeline,
            vec![
                sets,
                (K::ShaderModule, 2 * COUNTED),
                (K::PipelineLayout, COUNTED),
                (K::Pipeline, COUNTED),
            ],
        ),
        (
            Fault::ComputePipeline,
            vec![
                sets,
                (K::ShaderModule, COUNTED),
                (K::PipelineLayout, COUNTED),
                (K::Pipeline, COUNTED),
            ],
        ),
        (Fault::Fence, vec![sets, (K::Fence, COUNTED)]),
        (
            Fault::CommandBuffer,
            vec![sets, (K::CommandBuffer, COUNTED)],
        ),
        (Fault::Semaphore, vec![sets, (K::Semaphore, COUNTED)]),
        (
            Fault::DescriptorSet,
            vec![
                (K::DescriptorSetLayout, COUNTED),
                (K::DescriptorPool, COUNTED),
                (K::DescriptorSet, 2 * COUNTED),
            ],
        ),
    ];
    // Every case runs before the verdict, so a failure names each kind that was missed.
    let mut wrong = Vec::new();
    for (fault, expected) in cases {
        let (created, headline) = with_validated_context(&format!("per-frame {fault:?}"), |ctx| {
            faulty_loop(ctx, fault)
        });
        println!(
            "{fault:?}: objects created after frame 3: {headline} ({})",
            format_kinds(&created)
        );
        let want: u64 = expected
            .iter()
            .filter(|(k, _)| k.in_totals())
            .map(|(_, n)| n)
            .sum();
        assert_eq!(want > 0, fault != Fault::Clean, "{fault:?}: {want}");
        if (&created, headline) != (&expected, want) {
            wrong.push(format!(
                "{fault:?}: {headline} ({}), expected {want} ({})",
                format_kinds(&created),
                format_kinds(&expected)
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "created after frame 3:\n{}",
        wrong.join("\n")
    );
}

/// The counts a context starts with: its own command pool, nothing else.
#[test]
fn a_new_context_counts_only_its_command_pool_and_a_dropped_one_nothing() {
    let start = with_validated_context("counts at start", |ctx| ctx.object_counts());
    assert_eq!(start.live_by_kind(), [(ObjectKind::CommandPool, 1)]);
    assert_eq!((start.objects_created, start.objects_destroyed), (1, 0));
    assert_eq!(ObjectCounts::default().live(), 0);
}

#[test]
fn a_changed_graph_recompiles_and_an_unused_transient_set_is_freed() {
    with_validated_context("renderer-recompile", |ctx| {
        let f = fixture(ctx);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let out = output(ctx, usage);
        let desc = RendererDesc {
            frames_in_flight: 1,
            evict_after_frames: 2,
            ..RendererDesc::default()
        };
        let mut r = Renderer::new(ctx, desc).unwrap();
        r.render(ctx, frame(&f, &out, true), &FrameSync::default())
            .unwrap();
        r.render(ctx, frame(&f, &out, false), &FrameSync::default())
            .unwrap();
        r.render(ctx, frame(&f, &out, false), &FrameSync::default())
            .unwrap();
        assert_eq!((r.stats().compile_misses, r.stats().compile_hits), (2, 1));
        // A different structure (a clear-only frame) compiles again...
        for _ in 0..4 {
            let mut g = Graph::new();
            let h = g.import_image_to(
                "out",
                &out,
                ResourceState::TRANSFER_SRC,
                ResourceState::TRANSFER_SRC,
            );
            g.add_pass("clear")
                .color_attachment(h, Some(ClearValue::Color([0.0; 4])))
                .unwrap();
            r.render(ctx, g, &FrameSync::default()).unwrap();
        }
        r.wait_idle().unwrap();
        let s = r.stats();
        assert_eq!((s.compile_misses, s.compile_hits), (3, 4));
        // ...and the transient sets of the first structures, unused for more than two
        // frames, were freed.
        assert_eq!(s.transient_sets_evicted, 2, "{s:?}");
    });
}

#[test]
fn an_import_lacking_a_usage_flag_is_a_compile_error_naming_pass_resource_and_flag() {
    with_validated_context("renderer-usage", |ctx| {
        let f = fixture(ctx);
        // No SAMPLED usage, yet the second graph samples it.
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let src = output(ctx, usage);
        let out = output(ctx, usage);
        let mut g = Graph::new();
        let s = g.import_image("no-sampled source", &src, ResourceState::TRANSFER_SRC);
        let o = g.import_image("out", &out, ResourceState::UNDEFINED);
        let mut p = g.add_pass("samples it");
        p.read(s, AccessType::Sampled(ShaderStage::Fragment))
            .unwrap();
        p.color_attachment(o, None).unwrap();
        let (pipe, layout, sampler) = (&f.invert, &f.layout, &f.sampler);
        p.render(move |cmd| {
            cmd.bind_resources(pipe, 0, layout, &[Bind::Sampled(0, s, sampler)])?;
            cmd.draw(3, 1, 0, 0);
            Ok(())
        });
        let err = execute(ctx, g, CompileOptions::default()).expect_err("must fail");
        match &err {
            EngineError::Graph(GraphError::MissingUsage {
                pass,
                resource,
                missing,
                ..
            }) => {
                assert_eq!(pass, "samples it");
                assert_eq!(resource, "no-sampled source");
                assert_eq!(missing, "SAMPLED");
            }
            e => panic!("expected MissingUsage, got {e}"),
        }
        let text = err.to_string();
        assert!(
            text.contains("samples it")
                && text.contains("no-sampled source")
                && text.contains("SAMPLED"),
            "{text}"
        );
    });
}

#[test]
fn a_view_of_an_undeclared_handle_is_an_error_not_a_null_handle() {
    with_validated_context("renderer-undeclared", |ctx| {
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let out = output(ctx, usage);
        let mut g = Graph::new();
        let o = g.import_image("out", &out, ResourceState::UNDEFINED);
        let other = g.create_image("never declared here", GDesc::new(UNORM, N, N));
        let other = g
            .add_pass("writes other")
            .color_attachment(other, Some(ClearValue::Color([0.0; 4])))
            .unwrap();
        // Keep "writes other" alive: a later pass reads it.
        let mut p = g.add_pass("reads other");
        p.read(other, AccessType::TransferSrc).unwrap();
        p.side_effect();
        let mut p = g.add_pass("asks for it");
        p.color_attachment(o, Some(ClearValue::Color([0.0; 4])))
            .unwrap();
        p.render(move |cmd| {
            cmd.view(other)?;
            Ok(())
        });
        let err = execute(ctx, g, CompileOptions::default()).expect_err("must fail");
        let text = err.to_string();
        assert!(
            text.contains("asks for it") && text.contains("never declared here"),
            "{text}"
        );
    });
}

#[test]
fn drawing_in_a_pass_without_attachments_is_a_compile_error() {
    with_validated_context("renderer-draws", |ctx| {
        let mut g = Graph::new();
        let b = g.create_buffer("scratch", 256);
        let mut p = g.add_pass("draws nowhere");
        p.write_buffer(b, AccessType::TransferDst).unwrap();
        p.side_effect();
        p.render(|cmd| {
            cmd.draw(3, 1, 0, 0);
            Ok(())
        });
        let err = execute(ctx, g, CompileOptions::default()).expect_err("must fail");
        assert!(
            matches!(&err, EngineError::Graph(GraphError::DrawsWithoutAttachments { pass }) if pass == "draws nowhere"),
            "{err}"
        );
    });
}

#[test]
fn dispatch_inside_a_rendering_scope_is_an_error() {
    with_validated_context("renderer-dispatch", |ctx| {
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let out = output(ctx, usage);
        let mut g = Graph::new();
        let o = g.import_image("out", &out, ResourceState::UNDEFINED);
        let mut p = g.add_pass("renders");
        p.color_attachment(o, Some(ClearValue::Color([0.0; 4])))
            .unwrap();
        p.render(|cmd| cmd.dispatch(1, 1, 1));
        let err = execute(ctx, g, CompileOptions::default()).expect_err("must fail");
        assert!(
            err.to_string().contains("renders") && err.to_string().contains("vkCmdDispatch"),
            "{err}"
        );
    });
}

#[test]
fn push_constants_outside_the_layouts_ranges_are_an_error() {
    with_validated_context("renderer-push", |ctx| {
        let f = fixture(ctx);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let out = output(ctx, usage);
        // The checker pipeline has one 48-byte FRAGMENT range.
        let cases: [(&str, vk::ShaderStageFlags, u32); 3] = [
            ("wrong stage", vk::ShaderStageFlags::VERTEX, 0),
            ("past the end", vk::ShaderStageFlags::FRAGMENT, 16),
            ("fits", vk::ShaderStageFlags::FRAGMENT, 0),
        ];
        for (name, stages, offset) in cases {
            let mut g = Graph::new();
            let o = g.import_image("out", &out, ResourceState::UNDEFINED);
            let mut p = g.add_pass(name);
            p.color_attachment(o, Some(ClearValue::Color([0.0; 4])))
                .unwrap();
            let pipe = &f.fill;
            p.render(move |cmd| {
                cmd.bind_graphics_pipeline(pipe);
                let push = CheckerPush::new([1.0; 4], [0.0; 4], 4.0);
                cmd.push_constants(pipe, stages, offset, &push)?;
                cmd.draw(3, 1, 0, 0);
                Ok(())
            });
            let result = execute(ctx, g, CompileOptions::default());
            if name == "fits" {
                result.unwrap();
            } else {
                let err = result.expect_err(name).to_string();
                assert!(err.contains(name) && err.contains("push-constant"), "{err}");
            }
        }
    });
}
