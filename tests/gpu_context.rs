//! The headless context opens on whatever adapter the machine has (lavapipe in CI).

mod common;

#[test]
fn context_opens_with_adapter_limits() {
    let Some(ctx) = common::gpu() else { return };
    let limits = ctx.limits();
    assert_eq!(
        limits.max_storage_buffer_binding_size,
        ctx.adapter.limits().max_storage_buffer_binding_size
    );
    assert!(!ctx.report.name.is_empty());
    assert!(!calor::device::list_adapters().is_empty());
}
