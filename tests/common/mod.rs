//! Shared test helpers.
#![allow(dead_code)]

use std::sync::OnceLock;

/// One GPU context for the whole test binary. With `CI=true` a missing adapter fails the test;
/// elsewhere the test is skipped with a loud message.
pub fn gpu() -> Option<&'static calor::gpu::GpuContext> {
    static CTX: OnceLock<Option<calor::gpu::GpuContext>> = OnceLock::new();
    let ctx = CTX.get_or_init(|| match calor::gpu::GpuContext::new(None) {
        Ok(c) => Some(c),
        Err(e) => {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true and no GPU adapter: {e}");
            }
            eprintln!("\n*** SKIPPING GPU TEST: {e} ***\n");
            None
        }
    });
    ctx.as_ref()
}
