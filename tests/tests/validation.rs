//! The validation counter is real: a deliberately invalid Vulkan call raises it.

#![forbid(unsafe_code)]

use engine::context::{ContextDesc, Validation};
use engine::{vk, Context};

#[test]
fn invalid_call_raises_the_error_count() {
    let ctx = Context::new(&ContextDesc::for_tests("validation-counter")).expect(
        "Vulkan with VK_LAYER_KHRONOS_validation is required for tests (Debian packages mesa-vulkan-drivers, vulkan-validationlayers)",
    );
    assert!(ctx.validation_enabled());
    assert_eq!(
        ctx.validation_counts().errors,
        0,
        "{:?}",
        ctx.validation().messages()
    );

    // Invalid: a draw recorded with no bound pipeline, never submitted (`record_only`),
    // so the driver never executes it.
    probekit::probe::record_invalid_draw(&ctx).unwrap();

    let counts = ctx.validation_counts();
    assert!(
        counts.errors >= 1,
        "the invalid draw must be reported, got {counts}"
    );
    let messages = ctx.validation().messages().join("\n");
    assert!(
        messages.contains("vkCmdDraw"),
        "the message names the call: {messages}"
    );
}

#[test]
fn clean_context_reports_nothing_including_at_destruction() {
    let ctx = Context::new(&ContextDesc::for_tests("validation-clean")).unwrap();
    let counter = ctx.validation();
    drop(ctx);
    assert_eq!(counter.counts().total(), 0, "{:?}", counter.messages());
}

#[test]
fn unknown_device_is_a_typed_error() {
    let desc = ContextDesc {
        device_name: Some("does-not-exist".into()),
        validation: Validation::Off,
        ..ContextDesc::default()
    };
    match Context::new(&desc) {
        Err(engine::EngineError::DeviceNotFound {
            requested,
            available,
        }) => {
            assert_eq!(requested, "does-not-exist");
            assert!(!available.is_empty());
        }
        Err(e) => panic!("expected DeviceNotFound, got {e}"),
        Ok(_) => panic!("expected DeviceNotFound, got a context"),
    }
}

/// `Context` is shared between threads by design.
fn assert_send_sync<T: Send + Sync>() {}

#[test]
fn submissions_from_several_threads_are_externally_synchronised() {
    assert_send_sync::<Context>();
    let ctx = Context::new(&ContextDesc::for_tests("validation-threads")).unwrap();
    let counter = ctx.validation();
    let buffers: Vec<_> = (0..4)
        .map(|i| {
            engine::readback::host_buffer(
                &ctx,
                &format!("thread {i}"),
                4096,
                vk::BufferUsageFlags::TRANSFER_DST,
            )
            .unwrap()
        })
        .collect();
    // Four threads submit and wait at once; the layer's thread-safety checks report any
    // unsynchronised use of the queue or the command pool.
    std::thread::scope(|s| {
        for (i, b) in buffers.iter().enumerate() {
            let ctx = &ctx;
            s.spawn(move || {
                for k in 0..25u32 {
                    ctx.one_shot("fill", |cmd| {
                        cmd.fill_buffer(b, 0, vk::WHOLE_SIZE, i as u32 * 100 + k)
                    })
                    .unwrap();
                }
            });
        }
    });
    for (i, b) in buffers.iter().enumerate() {
        let word = u32::from_le_bytes(b.mapped().unwrap()[0..4].try_into().unwrap());
        assert_eq!(word, i as u32 * 100 + 24);
    }
    drop(buffers);
    drop(ctx);
    assert_eq!(counter.counts().total(), 0, "{:?}", counter.messages());
}
