//! Runs a compiled [`RenderGraph`] on the device.
//!
//! [`execute`] compiles the graph against the real device (format features, sample
//! counts, memory requirements), creates the transients inside the planned memory
//! blocks (aliased where lifetimes allow), records one command buffer that follows the
//! compiled schedule (one `vkCmdPipelineBarrier2` per pass, dynamic rendering for
//! attachment passes, a debug label and two timestamps per pass), submits it and waits.

use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::graph::{
    AttachmentInfo, BarrierBatch, BufferDesc, BufferHandle, CompileOptions, CompiledGraph,
    DeviceCaps, ExternalId, ImageDesc as GraphImageDesc, ImageHandle, MemoryModel,
    MemoryRequirements, RenderGraph, ResourceKind, SubresourceRange,
};
use crate::resources::{format_aspect, Buffer, Image, ImageDesc, MemoryBlock};
use ash::vk;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

/// A real object handed to the graph for an imported resource.
#[derive(Clone, Copy)]
pub enum ImportRef<'a> {
    /// An engine image.
    Image(&'a Image),
    /// An engine buffer.
    Buffer(&'a Buffer),
}

/// The Vulkan objects a resource resolved to for this execution.
#[derive(Debug, Clone, Copy, Default)]
pub struct BoundResource {
    /// Image handle (null for buffers).
    pub image: vk::Image,
    /// View of the whole image (2D, array or cube as created).
    pub view: vk::ImageView,
    /// Buffer handle (null for images).
    pub buffer: vk::Buffer,
}

/// What a pass's record callback gets: the command buffer, the device, and the real
/// objects behind the graph's handles.
pub struct PassContext {
    /// The device, for `cmd_*` calls.
    pub device: ash::Device,
    /// The command buffer, inside the pass's rendering scope for attachment passes.
    pub cmd: vk::CommandBuffer,
    /// Render area of an attachment pass.
    pub extent: Option<vk::Extent2D>,
    bound: Arc<Vec<BoundResource>>,
}

impl PassContext {
    /// The image behind `h`.
    pub fn image(&self, h: ImageHandle) -> vk::Image {
        self.bound
            .get(h.id.0 as usize)
            .map(|b| b.image)
            .unwrap_or_default()
    }

    /// A view of the whole image behind `h`.
    pub fn view(&self, h: ImageHandle) -> vk::ImageView {
        self.bound
            .get(h.id.0 as usize)
            .map(|b| b.view)
            .unwrap_or_default()
    }

    /// The buffer behind `h`.
    pub fn buffer(&self, h: BufferHandle) -> vk::Buffer {
        self.bound
            .get(h.id.0 as usize)
            .map(|b| b.buffer)
            .unwrap_or_default()
    }
}

/// The graph type whose passes record through a [`PassContext`].
pub type Graph<'cb> = RenderGraph<'cb, PassContext>;

/// GPU and CPU time of one pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PassTiming {
    /// Pass name.
    pub name: String,
    /// GPU time between the pass's two timestamps, in milliseconds (`None` if the queue
    /// has no timestamps).
    pub gpu_ms: Option<f64>,
    /// CPU time spent recording the pass (barriers, rendering begin/end, callback), ms.
    pub cpu_ms: f64,
}

/// What one execution produced.
#[derive(Debug, Clone)]
pub struct FrameReport {
    /// The compiled graph (schedule, barriers, memory plan) for inspection and DOT.
    pub compiled: CompiledGraph,
    /// Per scheduled pass, in order.
    pub timings: Vec<PassTiming>,
    /// CPU time of compile, ms.
    pub compile_ms: f64,
}

impl FrameReport {
    /// The per-pass timing table, as `--timings` prints it.
    pub fn timings_table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "{:<24} {:>10} {:>10}", "pass", "GPU ms", "CPU ms");
        for t in &self.timings {
            let gpu = t
                .gpu_ms
                .map(|g| format!("{g:.3}"))
                .unwrap_or_else(|| "n/a".into());
            let _ = writeln!(s, "{:<24} {:>10} {:>10.3}", t.name, gpu, t.cpu_ms);
        }
        let _ = writeln!(
            s,
            "{:<24} {:>10} {:>10.3}",
            "(graph compile)", "", self.compile_ms
        );
        let m = &self.compiled.memory;
        let _ = write!(
            s,
            "transient memory: {} bytes aliased, {} bytes without aliasing",
            m.aliased_bytes, m.unaliased_bytes
        );
        s
    }
}

/// Device capabilities for the formats a graph uses.
pub fn device_caps(ctx: &Context, formats: impl IntoIterator<Item = vk::Format>) -> DeviceCaps {
    let limits = &ctx.info().limits;
    let mut caps = DeviceCaps::new().with_sample_counts(
        limits.framebuffer_color_sample_counts,
        limits.framebuffer_depth_sample_counts,
    );
    for format in formats {
        let mut props3 = vk::FormatProperties3::default();
        let mut props2 = vk::FormatProperties2::default().push_next(&mut props3);
        // SAFETY: a pure query on the context's physical device.
        unsafe {
            ctx.instance().get_physical_device_format_properties2(
                ctx.physical_device(),
                format,
                &mut props2,
            )
        };
        caps = caps.with_format(format, props3.optimal_tiling_features);
    }
    caps
}

/// Memory requirements straight from the device, without creating objects.
pub struct DeviceMemoryModel<'a>(pub &'a Context);

impl MemoryModel for DeviceMemoryModel<'_> {
    fn image_requirements(
        &self,
        desc: &GraphImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> MemoryRequirements {
        let info = desc.to_create_info(usage);
        let query = vk::DeviceImageMemoryRequirements::default().create_info(&info);
        let mut out = vk::MemoryRequirements2::default();
        // SAFETY: a pure query with a valid create info (Vulkan 1.3 core).
        unsafe {
            self.0
                .device()
                .get_device_image_memory_requirements(&query, &mut out)
        };
        let r = out.memory_requirements;
        MemoryRequirements {
            size: r.size,
            alignment: r.alignment,
            memory_type_bits: r.memory_type_bits,
        }
    }

    fn buffer_requirements(
        &self,
        desc: &BufferDesc,
        usage: vk::BufferUsageFlags,
    ) -> MemoryRequirements {
        let info = vk::BufferCreateInfo::default()
            .size(desc.size.max(1))
            .usage(usage);
        let query = vk::DeviceBufferMemoryRequirements::default().create_info(&info);
        let mut out = vk::MemoryRequirements2::default();
        // SAFETY: a pure query with a valid create info.
        unsafe {
            self.0
                .device()
                .get_device_buffer_memory_requirements(&query, &mut out)
        };
        let r = out.memory_requirements;
        MemoryRequirements {
            size: r.size,
            alignment: r.alignment,
            memory_type_bits: r.memory_type_bits,
        }
    }
}

fn engine_desc(d: &GraphImageDesc, usage: vk::ImageUsageFlags) -> ImageDesc {
    ImageDesc {
        format: d.format,
        extent: d.extent,
        mip_levels: d.mip_levels,
        array_layers: d.array_layers,
        samples: d.samples,
        usage,
        cube: d.flags.contains(vk::ImageCreateFlags::CUBE_COMPATIBLE),
    }
}

/// Transient objects of one execution. Field order is drop order: images and buffers
/// before the memory blocks they are bound into.
struct Transients {
    views: Vec<(usize, vk::ImageView)>,
    images: Vec<Option<Image>>,
    buffers: Vec<Option<Buffer>>,
    _blocks: Vec<MemoryBlock>,
}

fn record_batch(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    batch: &BarrierBatch,
    bound: &[BoundResource],
) {
    if batch.is_empty() {
        return;
    }
    let images: Vec<_> = batch
        .images
        .iter()
        .map(|b| b.to_vk(bound[b.resource.0 as usize].image))
        .collect();
    let buffers: Vec<_> = batch
        .buffers
        .iter()
        .map(|b| b.to_vk(bound[b.resource.0 as usize].buffer))
        .collect();
    let memory: Vec<_> = batch.memory.iter().map(|b| b.to_vk()).collect();
    let dep = vk::DependencyInfo::default()
        .image_memory_barriers(&images)
        .buffer_memory_barriers(&buffers)
        .memory_barriers(&memory);
    // SAFETY: every handle in the barriers is alive for the whole submission.
    unsafe { ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
}

/// Compiles `graph` for this device, runs it once and waits for it.
///
/// `imports` maps every imported resource's [`ExternalId`] to the real object.
pub fn execute(
    ctx: &Context,
    mut graph: Graph<'_>,
    imports: &[(ExternalId, ImportRef<'_>)],
    options: CompileOptions,
) -> Result<FrameReport> {
    let started = Instant::now();
    let formats: Vec<vk::Format> = graph
        .decl()
        .resources
        .iter()
        .filter_map(|r| r.image_desc().map(|d| d.format))
        .collect();
    let caps = device_caps(ctx, formats);
    let compiled = graph.compile(&caps, &DeviceMemoryModel(ctx), options)?;
    let compile_ms = started.elapsed().as_secs_f64() * 1e3;

    // --- Memory and objects.
    let mut blocks = Vec::new();
    for (i, heap) in compiled.memory.heaps.iter().enumerate() {
        blocks.push(MemoryBlock::new(
            ctx,
            &format!("graph heap {i} ({:?})", heap.kind),
            heap.size,
            heap.alignment,
            heap.memory_type_bits,
        )?);
    }
    let nres = compiled.resources.len();
    let mut bound = vec![BoundResource::default(); nres];
    let mut transients = Transients {
        views: Vec::new(),
        images: (0..nres).map(|_| None).collect(),
        buffers: (0..nres).map(|_| None).collect(),
        _blocks: Vec::new(),
    };
    let import_map: HashMap<ExternalId, ImportRef<'_>> = imports.iter().copied().collect();
    for (i, res) in compiled.resources.iter().enumerate() {
        let decl = &graph.decl().resources[i];
        if let Some(ext) = res.imported {
            let object = import_map.get(&ext).ok_or_else(|| {
                EngineError::InvalidArgument(format!(
                    "imported resource '{}' ({ext:?}) was not given to execute",
                    res.name
                ))
            })?;
            bound[i] = match (object, &decl.kind) {
                (ImportRef::Image(img), ResourceKind::Image(_)) => BoundResource {
                    image: img.raw,
                    view: img.view,
                    buffer: vk::Buffer::null(),
                },
                (ImportRef::Buffer(buf), ResourceKind::Buffer(_)) => BoundResource {
                    buffer: buf.raw,
                    ..Default::default()
                },
                _ => {
                    return Err(EngineError::InvalidArgument(format!(
                        "imported resource '{}': image/buffer kind does not match the declaration",
                        res.name
                    )))
                }
            };
            continue;
        }
        let Some(alloc) = compiled.memory.allocations[i] else {
            continue;
        };
        let block = &blocks[alloc.heap];
        match &decl.kind {
            ResourceKind::Image(d) => {
                let desc = engine_desc(d, res.image_usage);
                // SAFETY: the plan placed this image at an offset aligned to its requirements
                // inside a block sized and typed for it; the block outlives the image
                // (Transients drops images first).
                let image = unsafe {
                    Image::new_bound(
                        ctx,
                        &res.name,
                        desc,
                        block.memory(),
                        block.offset() + alloc.offset,
                    )
                }?;
                bound[i] = BoundResource {
                    image: image.raw,
                    view: image.view,
                    buffer: vk::Buffer::null(),
                };
                transients.images[i] = Some(image);
            }
            ResourceKind::Buffer(d) => {
                // SAFETY: as for images: an aligned offset inside a block planned for it.
                let buffer = unsafe {
                    Buffer::new_bound(
                        ctx,
                        &res.name,
                        d.size.max(1),
                        res.buffer_usage,
                        block.memory(),
                        block.offset() + alloc.offset,
                    )
                }?;
                bound[i] = BoundResource {
                    buffer: buffer.raw,
                    ..Default::default()
                };
                transients.buffers[i] = Some(buffer);
            }
        }
    }
    transients._blocks = blocks;
    let bound = Arc::new(bound);

    // Attachment views: one per (resource, range) used as an attachment.
    let image_descs: Vec<(String, Option<GraphImageDesc>)> = graph
        .decl()
        .resources
        .iter()
        .map(|r| (r.name.clone(), r.image_desc().copied()))
        .collect();
    let mut attachment_views: HashMap<(usize, SubresourceRange), vk::ImageView> = HashMap::new();
    let mut view_for = |ctx: &Context,
                        transients: &mut Transients,
                        res: usize,
                        range: SubresourceRange|
     -> Result<vk::ImageView> {
        if let Some(v) = attachment_views.get(&(res, range)) {
            return Ok(*v);
        }
        let (name, desc) = &image_descs[res];
        let desc =
            desc.ok_or_else(|| EngineError::InvalidArgument(format!("'{name}' is not an image")))?;
        let r = range
            .resolve(&desc)
            .ok_or_else(|| EngineError::InvalidArgument(format!("range outside '{name}'")))?;
        let view_type = if r.layer_count > 1 {
            vk::ImageViewType::TYPE_2D_ARRAY
        } else {
            vk::ImageViewType::TYPE_2D
        };
        let info = vk::ImageViewCreateInfo::default()
            .image(bound[res].image)
            .view_type(view_type)
            .format(desc.format)
            .subresource_range(r.to_vk(format_aspect(desc.format)));
        // SAFETY: the image is alive for the execution; the view is destroyed at its end.
        let view = unsafe { ctx.device().create_image_view(&info, None) }
            .map_err(EngineError::vk("vkCreateImageView"))?;
        ctx.set_name(view, &format!("{name} attachment view"));
        transients.views.push((res, view));
        attachment_views.insert((res, range), view);
        Ok(view)
    };

    // --- Timestamps.
    let passes = compiled.schedule.len() as u32;
    let query_pool = if ctx.info().timestamps && passes > 0 {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(passes * 2);
        // SAFETY: valid create info; destroyed below after the wait.
        Some(
            unsafe { ctx.device().create_query_pool(&info, None) }
                .map_err(EngineError::vk("vkCreateQueryPool"))?,
        )
    } else {
        None
    };

    let mut cpu_ms = Vec::with_capacity(compiled.schedule.len());
    let result = ctx.submit_and_wait("render graph", |cmd| {
        let device = ctx.device();
        if let Some(pool) = query_pool {
            // SAFETY: resetting our own pool before first use, outside any render pass.
            unsafe { device.cmd_reset_query_pool(cmd, pool, 0, passes * 2) };
        }
        for (i, sp) in compiled.schedule.iter().enumerate() {
            let t0 = Instant::now();
            let name = &compiled.passes[sp.pass.0 as usize].name;
            ctx.shared().begin_label(cmd, name);
            if let Some(pool) = query_pool {
                // SAFETY: query index within the pool, reset above.
                unsafe {
                    device.cmd_write_timestamp2(
                        cmd,
                        vk::PipelineStageFlags2::TOP_OF_PIPE,
                        pool,
                        2 * i as u32,
                    )
                };
            }
            record_batch(ctx, cmd, &sp.barriers, &bound);
            let mut extent = None;
            if let Some(r) = &sp.rendering {
                // One attachment (with its resolve target, if any) as Vulkan wants it.
                let mut attach =
                    |a: &AttachmentInfo| -> Result<vk::RenderingAttachmentInfo<'static>> {
                        let view = view_for(ctx, &mut transients, a.resource.0 as usize, a.range)?;
                        let mut info = vk::RenderingAttachmentInfo::default()
                            .image_view(view)
                            .image_layout(a.layout)
                            .load_op(a.load_op)
                            .store_op(a.store_op);
                        if let Some(c) = a.clear {
                            info = info.clear_value(c.to_vk());
                        }
                        if let Some(res) = &a.resolve {
                            let rview =
                                view_for(ctx, &mut transients, res.resource.0 as usize, res.range)?;
                            info = info
                                .resolve_mode(res.mode)
                                .resolve_image_view(rview)
                                .resolve_image_layout(res.layout);
                        }
                        Ok(info)
                    };
                let colors = r
                    .color_attachments
                    .iter()
                    .map(&mut attach)
                    .collect::<Result<Vec<_>>>()?;
                let depth = r.depth_attachment.as_ref().map(&mut attach).transpose()?;
                let area = vk::Rect2D {
                    offset: vk::Offset2D::default(),
                    extent: r.extent,
                };
                let mut rendering = vk::RenderingInfo::default()
                    .render_area(area)
                    .layer_count(r.layer_count.max(1))
                    .color_attachments(&colors);
                if let Some(d) = depth.as_ref() {
                    rendering = rendering.depth_attachment(d);
                    // A combined depth/stencil format is attached as both, same view.
                    let has_stencil = r.depth_attachment.as_ref().is_some_and(|a| {
                        image_descs[a.resource.0 as usize].1.is_some_and(|d| {
                            format_aspect(d.format).contains(vk::ImageAspectFlags::STENCIL)
                        })
                    });
                    if has_stencil {
                        rendering = rendering.stencil_attachment(d);
                    }
                }
                let viewport = vk::Viewport {
                    x: 0.0,
                    y: 0.0,
                    width: r.extent.width as f32,
                    height: r.extent.height as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                };
                // SAFETY: views and images are alive; the pass's barriers above put every
                // attachment in the layout named here.
                unsafe {
                    device.cmd_begin_rendering(cmd, &rendering);
                    device.cmd_set_viewport(cmd, 0, &[viewport]);
                    device.cmd_set_scissor(cmd, 0, &[area]);
                }
                extent = Some(r.extent);
            }
            if let Some(record) = graph.take_record(sp.pass) {
                let mut pc = PassContext {
                    device: device.clone(),
                    cmd,
                    extent,
                    bound: bound.clone(),
                };
                record(&mut pc);
            }
            if sp.rendering.is_some() {
                // SAFETY: closes the rendering scope begun above.
                unsafe { device.cmd_end_rendering(cmd) };
            }
            if let Some(pool) = query_pool {
                // SAFETY: query index within the pool.
                unsafe {
                    device.cmd_write_timestamp2(
                        cmd,
                        vk::PipelineStageFlags2::ALL_COMMANDS,
                        pool,
                        2 * i as u32 + 1,
                    )
                };
            }
            ctx.shared().end_label(cmd);
            cpu_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        record_batch(ctx, cmd, &compiled.final_barriers, &bound);
        Ok(())
    });

    let gpu_ms: Vec<Option<f64>> = match (query_pool, &result) {
        (Some(pool), Ok(())) => {
            let mut stamps = vec![0u64; passes as usize * 2];
            // SAFETY: the submission finished (submit_and_wait), so results are available.
            let got = unsafe {
                ctx.device().get_query_pool_results(
                    pool,
                    0,
                    &mut stamps,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
            };
            let period = ctx.info().limits.timestamp_period as f64;
            (0..passes as usize)
                .map(|i| {
                    got.is_ok().then(|| {
                        stamps[2 * i + 1].saturating_sub(stamps[2 * i]) as f64 * period / 1e6
                    })
                })
                .collect()
        }
        _ => vec![None; passes as usize],
    };
    if let Some(pool) = query_pool {
        // SAFETY: the submission has finished (or failed and the queue idled).
        unsafe { ctx.device().destroy_query_pool(pool, None) };
    }
    for (_, view) in transients.views.drain(..) {
        // SAFETY: the submission has finished; views are ours.
        unsafe { ctx.device().destroy_image_view(view, None) };
    }
    drop(transients);
    result?;
    let timings = compiled
        .schedule
        .iter()
        .zip(cpu_ms.iter().zip(gpu_ms))
        .map(|(sp, (&cpu, gpu))| PassTiming {
            name: compiled.passes[sp.pass.0 as usize].name.clone(),
            gpu_ms: gpu,
            cpu_ms: cpu,
        })
        .collect();
    Ok(FrameReport {
        compiled,
        timings,
        compile_ms,
    })
}
