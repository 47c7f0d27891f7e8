//! Depth bias as lavapipe applies it, measured on the driver and checked against the
//! reference rasteriser (`reference::Pipeline::depth_bias`, `raster.rs` `depth_bias`):
//! triangles of varied slopes (flat, mild, steep slivers, perspective w, depths near 0,
//! near 1 and tiny), both windings, each drawn with its own `vkCmdSetDepthBias` (dynamic
//! state; positive, negative and zero constant and slope factors; positive, negative and
//! zero clamps) into `D32_SFLOAT` and `D16_UNORM` depth attachments, depth compare
//! ALWAYS with writes, read back and compared with the reference bit for bit.

#![forbid(unsafe_code)]

use engine::one_shot::{Attachment, ImageBarrier, Rendering};
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::readback;
use engine::resources::{Buffer, Image, ImageDesc};
use engine::{vk, Context};
use integration::with_lavapipe_context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reference::{
    draw, ClipVertex, CompareOp, DepthBias, DepthFormat, DepthOnly, Pipeline as RefPipeline,
    Samples, Target, Viewport,
};

/// Target size.
const N: u32 = 256;
/// Cell size: one triangle per cell, so no two triangles overlap.
const CELL: u32 = 32;
const CELLS: usize = ((N / CELL) * (N / CELL)) as usize;

/// One biased triangle: clip positions and its bias.
#[derive(Debug, Clone, Copy)]
struct BiasedTri {
    clip: [[f32; 4]; 3],
    bias: DepthBias,
}

/// Pixel coordinate to NDC.
fn ndc(p: f32) -> f32 {
    p / (N as f32 / 2.0) - 1.0
}

fn pick<T: Copy>(rng: &mut ChaCha8Rng, v: &[T]) -> T {
    v[rng.gen_range(0..v.len())]
}

/// A triangle in cell `c` with a random slope kind and bias.
fn triangle(rng: &mut ChaCha8Rng, c: usize) -> BiasedTri {
    let per_row = (N / CELL) as usize;
    let (cx, cy) = (
        (c % per_row) as f32 * CELL as f32,
        (c / per_row) as f32 * CELL as f32,
    );
    let kind = rng.gen_range(0..8);
    let mut xy: [[f32; 2]; 3] = std::array::from_fn(|_| {
        [
            cx + rng.gen_range(1.0f32..CELL as f32 - 1.0),
            cy + rng.gen_range(1.0f32..CELL as f32 - 1.0),
        ]
    });
    if kind == 2 {
        // A sliver: the third vertex close to the line through the first two.
        let t = rng.gen_range(0.2f32..0.8);
        let off = rng.gen_range(0.3f32..1.5);
        xy[2] = [
            xy[0][0] + t * (xy[1][0] - xy[0][0]) + off,
            xy[0][1] + t * (xy[1][1] - xy[0][1]) - off,
        ];
        for p in &mut xy[2] {
            *p = p.clamp(cx + 0.5, cx + CELL as f32 - 0.5);
        }
    }
    let z: [f32; 3] = match kind {
        // Flat.
        0 => [rng.gen_range(0.0f32..1.0); 3],
        // Steep.
        1 | 2 => [0.02, 0.98, rng.gen_range(0.0f32..1.0)],
        // Near 0, near 1, tiny, zero.
        3 => std::array::from_fn(|_| rng.gen_range(0.0f32..0.01)),
        4 => std::array::from_fn(|_| rng.gen_range(0.99f32..1.0)),
        5 => std::array::from_fn(|_| rng.gen_range(0.0f32..1e-6)),
        6 => [0.0; 3],
        _ => std::array::from_fn(|_| rng.gen_range(0.05f32..0.95)),
    };
    let perspective = rng.gen_range(0..4) == 0;
    let mut clip: [[f32; 4]; 3] = std::array::from_fn(|i| {
        let w = if perspective {
            rng.gen_range(0.5f32..3.0)
        } else {
            1.0
        };
        [ndc(xy[i][0]) * w, ndc(xy[i][1]) * w, z[i] * w, w]
    });
    if rng.gen::<bool>() {
        clip.swap(1, 2);
    }
    let constant = match rng.gen_range(0..3) {
        0 => pick(
            rng,
            &[0.0f32, 1.0, -1.0, 2.5, 100.0, -100.0, 1e4, -1e4, 0.3],
        ),
        _ => rng.gen_range(-50.0f32..50.0),
    };
    let slope = match rng.gen_range(0..3) {
        0 => pick(rng, &[0.0f32, 1.0, -1.0, 0.5, 4.0, -3.0, 1e-3]),
        _ => rng.gen_range(-8.0f32..8.0),
    };
    let clamp = match rng.gen_range(0..3) {
        0 => 0.0,
        1 => pick(rng, &[1e-3f32, -1e-3, 0.01, -0.01, 1e-6, -1e-6, 0.5]),
        _ => rng.gen_range(-0.02f32..0.02),
    };
    BiasedTri {
        clip,
        bias: DepthBias {
            constant,
            slope,
            clamp,
        },
    }
}

/// Renders `tris` (one draw each, its bias set dynamically) into a cleared (1.0) depth
/// attachment of `format` and returns the depth as the reference stores it: the float,
/// or the unorm code as an f32.
fn lavapipe_depth(ctx: &Context, format: vk::Format, tris: &[BiasedTri]) -> Vec<f32> {
    let vs = probekit::shaders::AGREE_DEPTH_VERT.words();
    let mut d = GraphicsPipelineDesc::new("depth bias", &vs, None, vk::Format::UNDEFINED);
    d.vertex_bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: 16,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    d.vertex_attributes = vec![vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32B32A32_SFLOAT,
        offset: 0,
    }];
    d.depth_format = Some(format);
    d.depth = Some(DepthState {
        compare: vk::CompareOp::ALWAYS,
        write: true,
        bias: None,
        clamp: false,
    });
    d.dynamic_depth_bias = true;
    let pipe = Pipeline::graphics(ctx, &d).unwrap();
    let verts: Vec<[f32; 4]> = tris.iter().flat_map(|t| t.clip).collect();
    let vbuf = Buffer::with_data(
        ctx,
        "depth bias vertices",
        bytemuck::cast_slice(&verts),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )
    .unwrap();
    let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let depth = Image::new(
        ctx,
        "depth bias target",
        ImageDesc::new(format, N, N),
        usage,
    )
    .unwrap();
    let rb = readback::readback_buffer(ctx, &depth).unwrap();
    ctx.one_shot("depth bias draws", |cmd| {
        let depth_stages = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        let to_attachment = ImageBarrier::new(
            &depth,
            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
            (
                depth_stages,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
        );
        let to_copy = ImageBarrier::new(
            &depth,
            (
                depth_stages,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            ),
            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
        let extent = vk::Extent2D {
            width: N,
            height: N,
        };
        let rendering = Rendering {
            extent,
            color: Vec::new(),
            depth: Some(Attachment::cleared(
                &depth,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                },
            )),
        };
        // The pipeline has dynamic depth bias and depth bias enabled.
        cmd.image_barriers(&[to_attachment]);
        cmd.render(&rendering, |r| {
            r.bind_pipeline(&pipe);
            r.set_full_viewport(extent);
            r.bind_vertex_buffers(0, &[(&vbuf, 0)]);
            for (i, t) in tris.iter().enumerate() {
                r.set_depth_bias(t.bias.constant, t.bias.clamp, t.bias.slope);
                r.draw(3, 1, 3 * i as u32, 0);
            }
            Ok(())
        })?;
        cmd.image_barriers(&[to_copy]);
        cmd.read_back(&depth, 0, &rb)
    })
    .unwrap();
    let bytes = rb.mapped().unwrap();
    match format {
        vk::Format::D16_UNORM => bytemuck::cast_slice::<u8, u16>(&bytes[..(2 * N * N) as usize])
            .iter()
            .map(|&k| k as f32)
            .collect(),
        _ => bytemuck::cast_slice::<u8, f32>(&bytes[..(4 * N * N) as usize]).to_vec(),
    }
}

/// The reference's depth for the same draws, stored as [`lavapipe_depth`] returns it.
fn reference_depth(fmt: DepthFormat, tris: &[BiasedTri]) -> Vec<f32> {
    let mut target = Target::with_depth_format(N, N, Samples::X1, fmt).unwrap();
    let mut p = RefPipeline::new(Viewport::full(N, N));
    p.depth = Some(reference::DepthState {
        compare: CompareOp::Always,
        write: true,
    });
    p.color_write = false;
    for t in tris {
        p.depth_bias = Some(t.bias);
        let v = t.clip.map(|c| ClipVertex::new(c, []));
        draw(&mut target, &p, &v, None, &DepthOnly).unwrap();
    }
    (0..N * N)
        // sample_depth decodes unorm codes to [0, 1]; quantize gives the code back exactly.
        .map(|i| fmt.quantize(target.sample_depth(i % N, i / N, 0).unwrap()))
        .collect()
}

fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits()
}

/// Depth bias on D32_SFLOAT and D16_UNORM: lavapipe's stored depth equals the
/// reference's for every pixel (goal and result: 0 mismatches).
#[test]
fn depth_bias_matches_reference() {
    with_lavapipe_context("depth-bias", |ctx| {
        let mut lines = Vec::new();
        let mut total_bad = 0;
        for (format, fmt) in [
            (vk::Format::D32_SFLOAT, DepthFormat::D32Float),
            (vk::Format::D16_UNORM, DepthFormat::D16Unorm),
        ] {
            let props = ctx.format_properties(format);
            if !props
                .optimal_tiling_features
                .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
            {
                lines.push(format!("{format:?}: not a depth attachment here, skipped"));
                continue;
            }
            let mut rng = ChaCha8Rng::seed_from_u64(0xb1a5 + fmt as u64);
            let (mut bad, mut covered, mut biased, mut clamped_bias, mut tris_n) = (0, 0, 0, 0, 0);
            for pass in 0..8 {
                let tris: Vec<BiasedTri> = (0..CELLS).map(|c| triangle(&mut rng, c)).collect();
                tris_n += tris.len();
                let got = lavapipe_depth(ctx, format, &tris);
                let want = reference_depth(fmt, &tris);
                // Unbiased reference, to count the pixels the bias moved.
                let plain: Vec<BiasedTri> = tris
                    .iter()
                    .map(|t| BiasedTri {
                        bias: DepthBias::default(),
                        ..*t
                    })
                    .collect();
                let unbiased = reference_depth(fmt, &plain);
                let clear = fmt.quantize(1.0);
                for i in 0..(N * N) as usize {
                    covered += (unbiased[i] != clear) as usize;
                    biased += !same(want[i], unbiased[i]) as usize;
                    if !same(got[i], want[i]) {
                        bad += 1;
                        if bad <= 12 {
                            let (x, y) = (i as u32 % N, i as u32 / N);
                            let c = (y / CELL * (N / CELL) + x / CELL) as usize;
                            eprintln!(
                                "{format:?} pass {pass} pixel ({x}, {y}) tri {:?}: lavapipe {:e} ({:#x}), reference {:e} ({:#x}), unbiased {:e}",
                                tris[c], got[i], got[i].to_bits(), want[i], want[i].to_bits(), unbiased[i]
                            );
                        }
                    }
                }
                clamped_bias += tris.iter().filter(|t| t.bias.clamp != 0.0).count();
            }
            total_bad += bad;
            lines.push(format!(
                "{format:?}: {bad}/{} pixels differ ({covered} covered, {biased} moved by the bias; {tris_n} triangles, {clamped_bias} with a clamp)",
                N * N * 8
            ));
        }
        println!("depth bias: {}", lines.join("; "));
        assert_eq!(total_bad, 0, "{}", lines.join("; "));
    });
}
