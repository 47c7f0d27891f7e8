//! `triangle`: a colour-interpolated triangle on a clear background, rendered headless
//! with dynamic rendering and written to a PNG. See samples/triangle/README.md.

use anyhow::Result;
use clap::Parser;
use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
use engine::resources::{Image, ImageDesc};
use engine::{shaders, vk, Context};
use samples::CommonArgs;
use std::process::ExitCode;

/// Renders one colour-interpolated triangle.
#[derive(Parser, Debug)]
#[command(about = "Renders a colour-interpolated triangle headless and writes a PNG")]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
}

/// The clear colour (linear), a dark blue-grey.
pub const CLEAR: [f32; 4] = [0.02, 0.02, 0.04, 1.0];

/// Push constants: three clip-space positions and three linear colours (std430 vec4s).
#[repr(C)]
#[derive(Clone, Copy)]
struct Push {
    positions: [[f32; 4]; 3],
    colors: [[f32; 4]; 3],
}

const PUSH: Push = Push {
    positions: [[0.0, -0.8, 0.0, 0.0], [0.8, 0.8, 0.0, 0.0], [-0.8, 0.8, 0.0, 0.0]],
    colors: [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
};

fn render(ctx: &Context, args: &CommonArgs) -> Result<()> {
    let (w, h) = (args.width, args.height);
    let format = vk::Format::R8G8B8A8_SRGB;
    let target = Image::new(
        ctx,
        "triangle colour",
        ImageDesc::new_2d(format, w, h, vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC),
    )?;
    let vs = shaders::spirv("triangle.vert")?;
    let fs = shaders::spirv("triangle.frag")?;
    let mut desc = GraphicsPipelineDesc::new("triangle", &vs, Some(&fs), format);
    desc.push_constants = vec![vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::VERTEX)
        .size(std::mem::size_of::<Push>() as u32)];
    let pipeline = Pipeline::graphics(ctx, &desc)?;

    let device = ctx.device();
    let readback = engine::readback::readback_buffer(ctx, &target)?;
    ctx.submit_and_wait("triangle frame", |cmd| {
        let range = target.full_range();
        let to_color = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::NONE)
            .dst_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .dst_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .image(target.raw)
            .subresource_range(range)];
        let attachments = [vk::RenderingAttachmentInfo::default()
            .image_view(target.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: CLEAR } })];
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent: vk::Extent2D { width: w, height: h } };
        let rendering = vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&attachments);
        let viewport = vk::Viewport { x: 0.0, y: 0.0, width: w as f32, height: h as f32, min_depth: 0.0, max_depth: 1.0 };
        let to_src = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
            .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .image(target.raw)
            .subresource_range(range)];
        // SAFETY: all handles are alive until submit_and_wait returns.
        unsafe {
            device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&to_color));
            device.cmd_begin_rendering(cmd, &rendering);
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
            device.cmd_set_viewport(cmd, 0, &[viewport]);
            device.cmd_set_scissor(cmd, 0, &[area]);
            let bytes = std::slice::from_raw_parts((&PUSH as *const Push).cast::<u8>(), std::mem::size_of::<Push>());
            device.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::VERTEX, 0, bytes);
            device.cmd_draw(cmd, 3, 1, 0, 0);
            device.cmd_end_rendering(cmd);
            device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&to_src));
        }
        engine::readback::record_copy_to_buffer(ctx, cmd, &target, 0, &readback);
        Ok(())
    })?;
    let pixels = readback.mapped().ok_or_else(|| anyhow::anyhow!("readback buffer not mapped"))?;
    samples::save_png(&args.out_path("triangle"), w, h, pixels)
}

fn main() -> ExitCode {
    samples::init_logging();
    let cli: Cli = samples::parse();
    samples::run_vulkan("triangle", &cli.common, |ctx| render(ctx, &cli.common))
}
