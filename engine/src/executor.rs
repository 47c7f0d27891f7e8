//! What running a render graph on the device reports, and the device queries compile
//! needs (format features, sample counts, memory requirements). The frame loop itself is
//! [`crate::renderer::Renderer`]; [`execute`] is its one-call form.

use crate::context::Context;
use crate::graph::{
    BufferDesc, CompiledGraph, DeviceCaps, ImageDesc as GraphImageDesc, MemoryModel,
    MemoryRequirements,
};
use ash::vk;
use std::fmt::Write as _;
use std::sync::Arc;

pub use crate::renderer::{execute, Graph, Pass};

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

/// What one finished frame produced.
#[derive(Debug, Clone)]
pub struct FrameReport {
    /// The compiled graph (schedule, barriers, memory plan) for inspection and DOT.
    pub compiled: Arc<CompiledGraph>,
    /// Per scheduled pass, in order.
    pub timings: Vec<PassTiming>,
    /// CPU time of planning (compile, or the cache look-up), ms.
    pub compile_ms: f64,
    /// Whether the compiled graph came from the renderer's cache.
    pub cache_hit: bool,
    /// The frame's submission serial.
    pub serial: u64,
    /// CPU time spent waiting for the frame slot (the GPU finishing an older frame), ms.
    pub wait_ms: f64,
    /// CPU time spent recording the command buffer, ms.
    pub record_ms: f64,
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
    let mut resolve = vk::PhysicalDeviceDepthStencilResolveProperties::default();
    let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut resolve);
    // SAFETY: a pure query with a correctly chained struct (Vulkan 1.2 core).
    unsafe {
        ctx.instance()
            .get_physical_device_properties2(ctx.physical_device(), &mut props)
    };
    let mut caps = DeviceCaps::new()
        .with_sample_counts(
            limits.framebuffer_color_sample_counts,
            limits.framebuffer_depth_sample_counts,
        )
        .with_depth_resolve_modes(resolve.supported_depth_resolve_modes);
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
