//! The core never allocates.

use super::core_sources;

/// `step()` cannot allocate: quadlab-core never names the `alloc` crate or
/// its types, and builds for thumbv7em-none-eabihf with no allocator at all
/// (CI stage `core-thumbv7em`), where a hidden `alloc` use would not link.
#[test]
fn core_sources_do_not_use_alloc() {
    for (name, text) in core_sources() {
        for (line_idx, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for forbidden in [
                "extern crate alloc",
                "alloc::",
                "Vec<",
                "vec!",
                "Box<",
                "String",
                "format!",
                "DMatrix",
                "DVector",
            ] {
                assert!(
                    !code.contains(forbidden),
                    "core/src/{name}:{}: uses {forbidden}",
                    line_idx + 1
                );
            }
        }
    }
}

/// The core calls no `f64::clamp`: its `min <= max` assertion formats floats
/// in the panic message, which cost the firmware about 10 KiB of its 96 KiB
/// flash (measured on the F3Discovery build); `math::clamp` is the same
/// limit without it.
#[test]
fn core_sources_do_not_call_f64_clamp() {
    for (name, text) in core_sources() {
        for (line_idx, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            assert!(
                !code.contains(".clamp("),
                "core/src/{name}:{}: use crate::math::clamp, not .clamp(",
                line_idx + 1
            );
        }
    }
}
