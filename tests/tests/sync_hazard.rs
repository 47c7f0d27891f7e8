//! Synchronization validation is really on: a graph compiled with the barrier before one
//! pass dropped (`CompileOptions::drop_barriers_before`) records a read-after-write
//! hazard, and the layer must report it as `SYNC-HAZARD-READ-AFTER-WRITE`. Without this
//! test, every barrier test in `graph_device.rs` would also pass with sync validation off.
//!
//! `ENGINE_SYNC_VALIDATION=off cargo test --release -p integration --test sync_hazard`
//! runs it without synchronization validation; it must then fail.

#![forbid(unsafe_code)]

use engine::executor::{execute, Graph};
use engine::graph::{AccessType, CompileOptions, ResourceState};
use engine::{readback, vk, Context, ContextDesc};

const SIZE: u64 = 64 * 1024;
const FILL: u32 = 0x2a2a_2a2a;

/// Two transfer passes: "fill" writes a transient buffer, "copy" reads it into a
/// host-visible import. Returns the validation messages and the bytes read back.
fn fill_then_copy(options: CompileOptions) -> (Vec<String>, Vec<u8>) {
    let ctx = Context::new(&ContextDesc::for_tests("sync hazard"))
        .expect("Vulkan with the validation layer (mesa-vulkan-drivers, vulkan-validationlayers)");
    assert!(ctx.validation_enabled());
    let counter = ctx.validation();
    let host = readback::host_buffer(&ctx, "host copy", SIZE, vk::BufferUsageFlags::TRANSFER_DST)
        .expect("host buffer");
    {
        let mut g = Graph::new();
        let scratch = g.create_buffer("scratch", SIZE);
        let host_h = g.import_buffer("host copy", &host, ResourceState::UNDEFINED);
        let scratch = {
            let mut pass = g.add_pass("fill");
            let out = pass.write_buffer(scratch, AccessType::TransferDst).unwrap();
            pass.record(move |cmd| cmd.fill_buffer(out, FILL));
            out
        };
        let mut pass = g.add_pass("copy");
        pass.read_buffer(scratch, AccessType::TransferSrc).unwrap();
        let dst = pass.write_buffer(host_h, AccessType::TransferDst).unwrap();
        pass.record(move |cmd| cmd.copy_buffer(scratch.into(), dst.into(), SIZE));
        execute(&ctx, g, options).expect("execute");
    }
    let bytes = host.mapped().expect("host-visible").to_vec();
    drop(host);
    drop(ctx);
    (counter.messages(), bytes)
}

#[test]
fn the_graphs_barrier_keeps_the_layer_quiet() {
    let (messages, bytes) = fill_then_copy(CompileOptions::default());
    assert!(messages.is_empty(), "{}", messages.join("\n"));
    assert!(bytes.iter().all(|&b| b == 0x2a), "the copy saw the fill");
}

#[test]
fn a_dropped_barrier_is_reported_as_a_sync_hazard() {
    let (messages, _) = fill_then_copy(CompileOptions {
        drop_barriers_before: Some("copy"),
        ..Default::default()
    });
    let text = messages.join("\n");
    assert!(
        text.contains("SYNC-HAZARD-READ-AFTER-WRITE"),
        "synchronization validation did not report the missing barrier between `fill` and \
         `copy` (is it enabled? ENGINE_SYNC_VALIDATION={:?}); messages:\n{text}",
        std::env::var("ENGINE_SYNC_VALIDATION").ok()
    );
    // It is this hazard: the copy reading what the fill wrote.
    assert!(text.contains("vkCmdCopyBuffer"), "{text}");
}
