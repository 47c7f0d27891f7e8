//! Binds checked against the shaders, on lavapipe with validation and synchronization
//! validation: a pipeline whose layout is reflected from its SPIR-V, a pass that declares
//! its sampled read with `Pass::sampled` and binds the token with `Commands::bind_set`.
//! Each way of getting the bind wrong is a typed error naming the pass, the pipeline, the
//! set and the binding (or the resource); the right bind renders the texture's colour
//! times the uniform tint, with no validation message.

#![forbid(unsafe_code)]

use engine::binding::{BindError, ShaderBind};
use engine::commands::Bind;
use engine::descriptors::{DescriptorSetLayout, Sampler, StaticSet};
use engine::executor::{execute, Graph};
use engine::graph::{
    AccessType, ClearValue, CompileOptions, ImageDesc as GDesc, ResourceState, ShaderStage,
};
use engine::pipeline::{ComputePipelineDesc, GraphicsPipelineDesc, Pipeline};
use engine::reflect::{ReflectedLayout, ShaderReflection};
use engine::resources::{Buffer, Image};
use engine::shaders::ShaderCompiler;
use engine::{readback, vk, Context, EngineError, Result};
use gpu_allocator::MemoryLocation;
use integration::fixtures::nearest_sampler;
use integration::with_validated_context;
use std::path::Path;

const N: u32 = 8;
const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// A full-screen triangle from the vertex index (no inputs, no descriptors).
const VERT: &str = "#version 450
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
";

/// Set 0: binding 0 a sampled texture, binding 1 a uniform tint.
const FRAG: &str = "#version 450
layout(set = 0, binding = 0) uniform sampler2D tex;
layout(set = 0, binding = 1) uniform Tint { vec4 tint; } u;
layout(location = 0) out vec4 o;
void main() { o = texture(tex, vec2(0.5)) * u.tint; }
";

/// The texture's colour: bytes 51, 102, 204, 255 (exact in UNORM8).
const TEXTURE: [f32; 4] = [0.2, 0.4, 0.8, 1.0];
/// The tint multiplies it.
const TINT: [f32; 4] = [1.0, 0.5, 0.5, 1.0];
/// `TEXTURE * TINT` in bytes: (0.2, 0.2, 0.4, 1.0) * 255.
const EXPECTED: [u8; 4] = [51, 51, 102, 255];

fn compile(name: &str, src: &str) -> Vec<u32> {
    // The sources include nothing, so any root does.
    ShaderCompiler::new(".")
        .unwrap()
        .compile_source(src, Path::new(name))
        .unwrap()
}

struct Fixture {
    pipeline: Pipeline,
    sampler: Sampler,
    tint: Buffer,
    out: Image,
}

fn fixture(ctx: &Context) -> Fixture {
    let (vs, fs) = (compile("bind.vert", VERT), compile("bind.frag", FRAG));
    let pipeline = Pipeline::graphics(
        ctx,
        &GraphicsPipelineDesc::reflected("sample", &vs, Some(&fs), UNORM),
    )
    .unwrap();
    let tint = Buffer::with_data(
        ctx,
        "tint",
        bytemuck::cast_slice(&TINT),
        vk::BufferUsageFlags::UNIFORM_BUFFER,
    )
    .unwrap();
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let out = Image::new(ctx, "out", GDesc::new(UNORM, N, N), usage).unwrap();
    Fixture {
        pipeline,
        sampler: nearest_sampler(ctx),
        tint,
        out,
    }
}

/// A graph drawing into the fixture's `out` (left in TRANSFER_SRC for the readback).
fn graph_into(f: &Fixture) -> (Graph<'_>, engine::graph::ImageHandle) {
    let mut g = Graph::new();
    let out = g.import_image_to(
        "out",
        &f.out,
        ResourceState::UNDEFINED,
        ResourceState::TRANSFER_SRC,
    );
    (g, out)
}

/// Runs `g` and returns `out`'s bytes.
fn run_and_read(ctx: &Context, f: &Fixture, g: Graph<'_>) -> Result<Vec<u8>> {
    execute(ctx, g, CompileOptions::default())?;
    readback::read_image(ctx, &f.out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0)
}

/// What the "lit" pass binds.
#[derive(Clone, Copy)]
enum Case {
    /// Binding 0 and 1, as declared.
    Right,
    /// Only binding 0: binding 1 is missing.
    Missing,
    /// Bindings 0 and 1, and a binding 2 no shader declares.
    Undeclared,
    /// Binding 1 as a storage buffer: the shader declares a uniform buffer.
    WrongType,
    /// Declares a second sampled read (`spare`) and binds only the first.
    DeclaredNotBound,
}

/// A pass "fill" clears a transient to `TEXTURE`; the pass "lit" samples it with the
/// reflected pipeline into `out` (left in TRANSFER_SRC), binding as `case` says. Returns
/// `out`'s bytes.
fn run(ctx: &Context, f: &Fixture, case: Case) -> Result<Vec<u8>> {
    let (mut g, out) = graph_into(f);
    let fill = |g: &mut Graph<'_>, name: &str| -> Result<_> {
        let t = g.create_image(name, GDesc::new(UNORM, N, N));
        let mut p = g.add_pass(&format!("fill {name}"));
        let t = p.color_attachment(t, Some(ClearValue::Color(TEXTURE)))?;
        p.render(|_| Ok(()));
        Ok(t)
    };
    let texture = fill(&mut g, "texture")?;
    let spare = match case {
        Case::DeclaredNotBound => Some(fill(&mut g, "spare")?),
        _ => None,
    };
    let mut p = g.add_pass("lit");
    let tex = p.sampled(texture, ShaderStage::Fragment)?;
    if let Some(spare) = spare {
        // Declared, so the graph orders and barriers it, but never bound below.
        let _unbound = p.sampled(spare, ShaderStage::Fragment)?;
    }
    p.color_attachment(out, Some(ClearValue::Color([0.0; 4])))?;
    let (pipe, sampler, tint) = (&f.pipeline, &f.sampler, &f.tint);
    p.render(move |cmd| {
        cmd.bind_graphics_pipeline(pipe);
        let sampled = ShaderBind::Sampled(0, tex, sampler);
        match case {
            Case::Right | Case::DeclaredNotBound => {
                cmd.bind_set(pipe, 0, &[sampled, ShaderBind::Uniform(1, tint)])?
            }
            Case::Missing => cmd.bind_set(pipe, 0, &[sampled])?,
            Case::Undeclared => cmd.bind_set(
                pipe,
                0,
                &[
                    sampled,
                    ShaderBind::Uniform(1, tint),
                    ShaderBind::Uniform(2, tint),
                ],
            )?,
            Case::WrongType => cmd.bind_set(pipe, 0, &[sampled, ShaderBind::Storage(1, tint)])?,
        }
        cmd.draw(3, 1, 0, 0);
        Ok(())
    });
    run_and_read(ctx, f, g)
}

/// Runs `case`, which must fail with a [`BindError`]; returns it and the whole message.
fn bind_error(name: &str, case: Case) -> (BindError, String) {
    with_validated_context(name, |ctx| {
        let f = fixture(ctx);
        match run(ctx, &f, case) {
            Err(EngineError::Bind(e)) => {
                let text = EngineError::Bind(e.clone()).to_string();
                (e, text)
            }
            Err(other) => panic!("expected a bind error, got {other}"),
            Ok(_) => panic!("expected a bind error, the frame rendered"),
        }
    })
}

#[test]
fn a_binding_the_shaders_declare_but_the_pass_does_not_give_names_pass_set_and_binding() {
    let (err, text) = bind_error("bind-missing", Case::Missing);
    assert_eq!(
        err,
        BindError::Missing {
            pass: "lit".into(),
            pipeline: "sample".into(),
            set: 0,
            binding: 1,
            name: "u".into(),
            declared: "uniform buffer",
        }
    );
    assert_eq!(
        text,
        "binding: pass `lit`: pipeline `sample` set 0 binding 1 (`u`, uniform buffer) is declared in the shaders but not given"
    );
}

#[test]
fn a_binding_given_but_not_declared_names_pass_set_and_binding() {
    let (err, text) = bind_error("bind-undeclared", Case::Undeclared);
    assert_eq!(
        err,
        BindError::Undeclared {
            pass: "lit".into(),
            pipeline: "sample".into(),
            set: 0,
            binding: 2,
            given: "uniform buffer",
        }
    );
    assert_eq!(
        text,
        "binding: pass `lit`: pipeline `sample` set 0 binding 2 is given (uniform buffer) but not declared in the shaders"
    );
}

#[test]
fn a_binding_given_with_the_wrong_descriptor_type_names_both_types() {
    let (err, text) = bind_error("bind-wrong-type", Case::WrongType);
    assert_eq!(
        err,
        BindError::WrongType {
            pass: "lit".into(),
            pipeline: "sample".into(),
            set: 0,
            binding: 1,
            name: "u".into(),
            declared: "uniform buffer",
            given: "storage buffer",
        }
    );
    assert_eq!(
        text,
        "binding: pass `lit`: pipeline `sample` set 0 binding 1 (`u`) is declared as uniform buffer but given as storage buffer"
    );
}

#[test]
fn a_declared_read_never_bound_fails_at_the_end_of_the_pass_naming_pass_and_resource() {
    let (err, text) = bind_error("bind-declared-not-bound", Case::DeclaredNotBound);
    assert_eq!(
        err,
        BindError::DeclaredNotBound {
            pass: "lit".into(),
            resource: "spare".into(),
            access: "a sampled read",
        }
    );
    assert_eq!(
        text,
        "binding: pass `lit` declared a sampled read of `spare` but bound it to no set"
    );
}

#[test]
fn the_right_bind_renders_the_texture_times_the_tint() {
    with_validated_context("bind-right", |ctx| {
        let f = fixture(ctx);
        // The reflected layout: set 0 with the two bindings, fragment stage only.
        let set = f.pipeline.reflection().unwrap().set(0).unwrap().clone();
        let got: Vec<_> = set
            .bindings
            .iter()
            .map(|b| (b.binding, b.ty, b.count, b.stages, b.name.as_str()))
            .collect();
        let fs = vk::ShaderStageFlags::FRAGMENT;
        assert_eq!(
            got,
            [
                (0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1, fs, "tex"),
                (1, vk::DescriptorType::UNIFORM_BUFFER, 1, fs, "u"),
            ]
        );
        assert_eq!(f.pipeline.set_layout(0).unwrap().bindings.len(), 2);
        let bytes = run(ctx, &f, Case::Right).unwrap();
        assert_eq!(bytes.len(), (N * N * 4) as usize);
        for (i, px) in bytes.chunks_exact(4).enumerate() {
            assert_eq!(px, EXPECTED, "pixel {i}");
        }
    });
}

/// A compute shader writing `value * 3` into a storage buffer, its layout reflected, the
/// buffer declared with `Pass::storage_buffer_write` and bound with its token.
#[test]
fn a_reflected_compute_pipeline_writes_through_a_bound_storage_token() {
    const COMP: &str = "#version 450
layout(local_size_x = 4) in;
layout(set = 0, binding = 0) buffer Out { uint v[]; } outs;
layout(push_constant) uniform Push { uint value; } pc;
void main() { outs.v[gl_GlobalInvocationID.x] = pc.value * 3u + gl_GlobalInvocationID.x; }
";
    with_validated_context("bind-compute", |ctx| {
        let cs = compile("bind.comp", COMP);
        let pipe =
            Pipeline::compute_with(ctx, &ComputePipelineDesc::reflected("triple", &cs)).unwrap();
        let r = pipe.reflection().unwrap();
        assert_eq!(r.sets[0].bindings[0].ty, vk::DescriptorType::STORAGE_BUFFER);
        assert_eq!(r.sets[0].bindings[0].stages, vk::ShaderStageFlags::COMPUTE);
        let push: Vec<_> = pipe
            .push_ranges()
            .iter()
            .map(|r| (r.stage_flags, r.offset, r.size))
            .collect();
        assert_eq!(push, [(vk::ShaderStageFlags::COMPUTE, 0, 4)]);
        let host = Buffer::new(
            ctx,
            "triple out",
            16,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuToCpu,
        )
        .unwrap();
        let mut g = Graph::new();
        let b = g.import_buffer("out", &host, ResourceState::UNDEFINED);
        let mut p = g.add_pass("triple");
        let (_, out) = p.storage_buffer_write(b, ShaderStage::Compute).unwrap();
        let pipe = &pipe;
        p.record(move |cmd| {
            cmd.bind_compute_pipeline(pipe);
            cmd.bind_set(pipe, 0, &[ShaderBind::StorageBuffer(0, out)])?;
            cmd.push_constants(pipe, vk::ShaderStageFlags::COMPUTE, 0, &14u32)?;
            cmd.dispatch(1, 1, 1)
        });
        p.side_effect();
        execute(ctx, g, CompileOptions::default()).unwrap();
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(host.mapped().unwrap());
        assert_eq!(words, [42, 43, 44, 45]);
    });
}

/// A pipeline with a hand-written layout (here made from the reflected set with
/// `DescriptorSetLayout::from_reflection`) still binds with the old `bind_resources`
/// and gives the same pixels; `bind_set` on it is a typed error, since there is nothing
/// reflected to check against.
#[test]
fn a_hand_written_layout_binds_with_bind_resources_and_refuses_bind_set() {
    with_validated_context("bind-hand-written", |ctx| {
        let f = fixture(ctx);
        let (vs, fs) = (compile("bind.vert", VERT), compile("bind.frag", FRAG));
        let reflected =
            ReflectedLayout::from_spirv(&[("bind.vert", &vs), ("bind.frag", &fs)]).unwrap();
        let layout =
            DescriptorSetLayout::from_reflection(ctx, "hand set 0", reflected.set(0).unwrap())
                .unwrap();
        assert_eq!(
            layout.bindings,
            [
                (0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
                (1, vk::DescriptorType::UNIFORM_BUFFER)
            ]
        );
        let mut d = GraphicsPipelineDesc::new("hand", &vs, Some(&fs), UNORM);
        d.set_layouts = vec![layout.raw];
        let hand = Pipeline::graphics(ctx, &d).unwrap();
        assert!(hand.reflection().is_none());
        // reflect_layout with a hand-written layout as well is refused.
        let mut both = GraphicsPipelineDesc::reflected("both", &vs, Some(&fs), UNORM);
        both.set_layouts = vec![layout.raw];
        let err = Pipeline::graphics(ctx, &both).err().expect("must fail");
        assert_eq!(
            err.to_string(),
            "invalid argument: pipeline 'both': reflect_layout derives the layout from the shaders, so set_layouts and push_constants must be empty"
        );
        for use_bind_set in [false, true] {
            let (mut g, out) = graph_into(&f);
            let t = g.create_image("texture", GDesc::new(UNORM, N, N));
            let mut p = g.add_pass("fill texture");
            let t = p
                .color_attachment(t, Some(ClearValue::Color(TEXTURE)))
                .unwrap();
            p.render(|_| Ok(()));
            let mut p = g.add_pass("old api");
            p.read(t, AccessType::Sampled(ShaderStage::Fragment))
                .unwrap();
            p.color_attachment(out, Some(ClearValue::Color([0.0; 4])))
                .unwrap();
            let (hand, layout, sampler, tint) = (&hand, &layout, &f.sampler, &f.tint);
            p.render(move |cmd| {
                cmd.bind_graphics_pipeline(hand);
                if use_bind_set {
                    cmd.bind_set(hand, 0, &[ShaderBind::Uniform(1, tint)])?;
                }
                cmd.bind_resources(
                    hand,
                    0,
                    layout,
                    &[Bind::Sampled(0, t, sampler), Bind::Uniform(1, tint)],
                )?;
                cmd.draw(3, 1, 0, 0);
                Ok(())
            });
            let result = execute(ctx, g, CompileOptions::default());
            if use_bind_set {
                let err = result.expect_err("must fail");
                assert!(
                    matches!(&err, EngineError::Bind(BindError::NotReflected { pass, pipeline })
                        if pass == "old api" && pipeline == "hand"),
                    "{err}"
                );
                continue;
            }
            result.unwrap();
            let bytes = readback::read_image(ctx, &f.out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0)
                .unwrap();
            for (i, px) in bytes.chunks_exact(4).enumerate() {
                assert_eq!(px, EXPECTED, "pixel {i}");
            }
        }
    });
}

/// A full-screen triangle whose `w` is the tint block's alpha (1), so the vertex stage
/// reads the block as well as the fragment stage.
const VERT_TINT: &str = "#version 450
layout(set = 0, binding = 0) uniform Tint { vec4 tint; } u;
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, u.tint.a);
}
";

/// The tint block's colour, from the same binding.
const FRAG_TINT: &str = "#version 450
layout(set = 0, binding = 0) uniform Tint { vec4 tint; } u;
layout(location = 0) out vec4 o;
void main() { o = u.tint; }
";

/// The tint block, written into a graph buffer by a transfer pass; the "tinted" pass
/// draws with the two-stage pipeline and declares the block for `stages` (with
/// `Pass::uniform_in`) or, with `None`, for the fragment stage only (`Pass::uniform`).
fn run_tinted(
    ctx: &Context,
    f: &Fixture,
    pipe: &Pipeline,
    stages: Option<vk::ShaderStageFlags>,
) -> Result<Vec<u8>> {
    let (mut g, out) = graph_into(f);
    let block = g.create_buffer("tint block", 16);
    let mut p = g.add_pass("tint upload");
    let block = p.write_buffer(block, AccessType::TransferDst)?;
    p.record(move |cmd| cmd.update_buffer(block, bytemuck::cast_slice(&TEXTURE)));
    let mut p = g.add_pass("tinted");
    let token = match stages {
        Some(stages) => p.uniform_in(block, stages)?,
        None => p.uniform(block, ShaderStage::Fragment)?,
    };
    p.color_attachment(out, Some(ClearValue::Color([0.0; 4])))?;
    p.render(move |cmd| {
        cmd.bind_graphics_pipeline(pipe);
        cmd.bind_set(pipe, 0, &[ShaderBind::UniformBuffer(0, token)])?;
        cmd.draw(3, 1, 0, 0);
        Ok(())
    });
    run_and_read(ctx, f, g)
}

/// A block both stages read, declared for the fragment stage only, would get no barrier
/// before the vertex stage reads it: `bind_set` refuses it, naming the stages. Declared
/// for both with `Pass::uniform_in` (one token), it renders the block's colour; no stage
/// at all is a graph error naming the pass and the resource.
#[test]
fn a_block_a_stage_reads_without_a_declaration_for_that_stage_is_an_error_naming_the_stages() {
    with_validated_context("bind-stages", |ctx| {
        let f = fixture(ctx);
        let (vs, fs) = (
            compile("tint.vert", VERT_TINT),
            compile("tint.frag", FRAG_TINT),
        );
        let pipe = Pipeline::graphics(
            ctx,
            &GraphicsPipelineDesc::reflected("tinted", &vs, Some(&fs), UNORM),
        )
        .unwrap();
        let both = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        assert_eq!(
            pipe.reflection().unwrap().set(0).unwrap().bindings[0].stages,
            both
        );
        let err = run_tinted(ctx, &f, &pipe, None).expect_err("must fail");
        let EngineError::Bind(bind) = &err else {
            panic!("expected a bind error, got {err}");
        };
        assert_eq!(
            *bind,
            BindError::StageNotDeclared {
                pass: "tinted".into(),
                pipeline: "tinted".into(),
                set: 0,
                binding: 0,
                name: "u".into(),
                resource: "tint block".into(),
                used: both,
                declared: vk::ShaderStageFlags::FRAGMENT,
            }
        );
        assert_eq!(
            err.to_string(),
            "binding: pass `tinted`: pipeline `tinted` set 0 binding 0 (`u`) is used by the vertex+fragment stage(s), but `tint block` is declared for fragment"
        );
        let bytes = run_tinted(ctx, &f, &pipe, Some(both)).unwrap();
        for (i, px) in bytes.chunks_exact(4).enumerate() {
            assert_eq!(px, [51, 102, 204, 255], "pixel {i}");
        }
        let err = run_tinted(ctx, &f, &pipe, Some(vk::ShaderStageFlags::empty()))
            .expect_err("must fail")
            .to_string();
        assert_eq!(
            err,
            "render graph: pass `tinted`: `tint block` is declared for no stage; give one or more of the vertex, fragment and compute stages"
        );
    });
}

/// A static set (a material: engine texture and buffer, written once) is checked against
/// the shaders when it is made, naming the set and the binding, and against the
/// pipeline when it is bound; the right one renders the texture times the tint.
#[test]
fn a_static_set_is_checked_when_made_and_when_bound() {
    with_validated_context("bind-static", |ctx| {
        let f = fixture(ctx);
        let (vs, fs) = (compile("bind.vert", VERT), compile("bind.frag", FRAG));
        let shaders =
            ReflectedLayout::from_spirv(&[("bind.vert", &vs), ("bind.frag", &fs)]).unwrap();
        let texel: Vec<u8> = TEXTURE.iter().map(|c| (c * 255.0).round() as u8).collect();
        let texture =
            engine::scene::gpu::upload_texture(ctx, "static texture", 1, 1, &texel, UNORM, 1)
                .unwrap();
        let made = |binds: &[ShaderBind<'_>]| {
            StaticSet::new(ctx, "material 0", &shaders, 0, binds).map_err(|e| e.to_string())
        };
        let err = made(&[ShaderBind::Texture(0, &texture, &f.sampler)]).err();
        assert_eq!(
            err.as_deref(),
            Some("binding: static set `material 0` for `bind.vert+bind.frag` set 0: binding 1 (`u`, uniform buffer) is declared in the shaders but not given")
        );
        let err = made(&[
            ShaderBind::Texture(0, &texture, &f.sampler),
            ShaderBind::Storage(1, &f.tint),
        ])
        .err();
        assert_eq!(
            err.as_deref(),
            Some("binding: static set `material 0` for `bind.vert+bind.frag` set 0: binding 1 (`u`) is declared as uniform buffer but given as storage buffer")
        );
        let set = made(&[
            ShaderBind::Texture(0, &texture, &f.sampler),
            ShaderBind::Uniform(1, &f.tint),
        ])
        .unwrap();
        // Bound to a pipeline whose set 0 is declared otherwise (one uniform block, two
        // stages): refused, naming both layouts.
        let (tvs, tfs) = (
            compile("tint.vert", VERT_TINT),
            compile("tint.frag", FRAG_TINT),
        );
        let tinted = Pipeline::graphics(
            ctx,
            &GraphicsPipelineDesc::reflected("tinted", &tvs, Some(&tfs), UNORM),
        )
        .unwrap();
        for (pipe, ok) in [(&tinted, false), (&f.pipeline, true)] {
            let (mut g, out) = graph_into(&f);
            let mut p = g.add_pass("material");
            p.color_attachment(out, Some(ClearValue::Color([0.0; 4])))
                .unwrap();
            let set = &set;
            p.render(move |cmd| {
                cmd.bind_graphics_pipeline(pipe);
                cmd.bind_static_set(pipe, 0, set)?;
                cmd.draw(3, 1, 0, 0);
                Ok(())
            });
            let result = execute(ctx, g, CompileOptions::default());
            if !ok {
                assert_eq!(
                    result.expect_err("must fail").to_string(),
                    "binding: pass `material`: pipeline `tinted` set 0 is declared as [0: uniform buffer x1 (vertex+fragment)] but static set `material 0` was made for [0: combined image sampler x1 (fragment), 1: uniform buffer x1 (fragment)]"
                );
                continue;
            }
            result.unwrap();
            let bytes = readback::read_image(ctx, &f.out, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, 0)
                .unwrap();
            for (i, px) in bytes.chunks_exact(4).enumerate() {
                assert_eq!(px, EXPECTED, "pixel {i}");
            }
        }
    });
}

/// Every stage the test crates embed (each crate's `shaders/`, compiled by its build
/// script) is SPIR-V whose entry point reflects, and its GLSL came with it.
#[test]
fn every_embedded_shader_reflects() {
    let all = [
        probekit::shaders::ALL,
        integration::shaders::ALL,
        samples::shaders::ALL,
    ];
    for shader in all.into_iter().flatten() {
        let r = ShaderReflection::new(shader.name, &shader.words()).unwrap();
        assert!(!r.stage.is_empty(), "{}", shader.name);
        assert!(
            shader.source().starts_with("#version 450"),
            "{}",
            shader.name
        );
    }
}
