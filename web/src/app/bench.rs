//! Benchmarks of the core compiled to wasm, called by `cargo xtask bench`
//! (`tests/e2e/bench.mjs`) in headless Chromium. The workloads are the
//! core's own (`quadlab_core::bench`), the same ones `quadlab bench` times
//! natively, so the two figures compare like with like.

use quadlab_core::bench::Workload;
use wasm_bindgen::prelude::*;

/// Run the core workload `name` (e.g. `"newton-euler-rk4"`) for about
/// `seconds` [s] of wall time on this thread, as `quadlab bench` does
/// (`Workload::steps_per_second`: a warm-up, then the faster of two timed
/// runs), and return its speed [steps/s]. Blocks the page meanwhile: a
/// benchmark hook, not for the UI.
#[wasm_bindgen]
pub fn bench_steps_per_second(name: &str, seconds: f64) -> Result<f64, JsValue> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(JsValue::from_str("seconds: must be > 0"));
    }
    let workload = Workload::named(name)
        .ok_or_else(|| JsValue::from_str(&format!("unknown workload '{name}'")))?
        .map_err(|e| JsValue::from_str(&e.to_string()))?;
    let perf = web_sys::window()
        .and_then(|w| w.performance())
        .ok_or_else(|| JsValue::from_str("no performance clock"))?;
    workload
        .steps_per_second(seconds, || perf.now() / 1000.0)
        .map_err(|e| JsValue::from_str(&e.to_string()))
}

/// Time the core's auto-tune of all four axes (`bench::flight::
/// autotune_all_axes`, the `fig8-roll-step` vehicle) `runs` times and return
/// the median wall time of one tune [ms].
#[wasm_bindgen]
pub fn bench_autotune_ms(runs: u32) -> Result<f64, JsValue> {
    let perf = web_sys::window()
        .and_then(|w| w.performance())
        .ok_or_else(|| JsValue::from_str("no performance clock"))?;
    let mut times = Vec::new();
    for _ in 0..runs.max(1) {
        let t0 = perf.now();
        let gains = quadlab_core::bench::flight::autotune_all_axes()
            .map_err(|e| JsValue::from_str(&e.to_string()))?;
        times.push(perf.now() - t0);
        std::hint::black_box(gains);
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}
