//! Fixed benchmark workloads, so that `quadlab bench` (native) and the browser
//! build (wasm, `cargo xtask bench`) time exactly the same steps.
//!
//! Timing is the caller's: the core has no clock. A workload runs in batches
//! of [`BATCH_STEPS`] steps (10 s simulated at dt = 1 ms) from the same start,
//! with small alternating rotor inputs, so every batch does the same work.
//! The flight-stack workloads (auto-tune, closed-loop roll steps) are in
//! [`flight`], the protocol decoder's (a telemetry stream, timed natively
//! only) in [`protocol`].

pub mod flat;
pub mod flight;
pub mod protocol;

use crate::model::params::VehicleParams;
use crate::sim::integrate::Integrator;
use crate::sim::{ModelKind, SimError, Simulator, hover_state};
use nalgebra::Vector3;

/// Steps per batch.
pub const BATCH_STEPS: u32 = 10_000;

/// Wall time [s] a timer runs a workload untimed before timing it, in
/// `quadlab bench` and in the browser alike. Chromium first runs wasm
/// compiled by its baseline compiler and swaps in the optimised code only
/// at a later call: without the warm-up the first workload timed in the
/// page ran at 3.3–3.5 M steps/s and the same one timed again at
/// 4.2–4.5 M (measured 2026-12-24).
pub const WARM_UP_S: f64 = 0.5;

/// Timed runs of a workload after its warm-up, in `quadlab bench` and in
/// the browser alike; the faster one is reported. One in five whole bench
/// runs on 2026-12-24 timed the page's Newton–Euler workload at 4.4 M
/// steps/s where the runs around it gave 5.2–5.4 M: a slow minute of the
/// shared host, or the optimised code arriving late.
pub const TIMED_RUNS: u32 = 2;

/// Steps between input switches within a batch.
const SWITCH_EVERY: u32 = 500;

/// The benchmarked (name, model, integrator) cases, in report order.
pub const WORKLOADS: [(&str, ModelKind, Integrator); 5] = [
    ("newton-euler-rk4", ModelKind::NewtonEuler, Integrator::Rk4),
    (
        "newton-euler-euler",
        ModelKind::NewtonEuler,
        Integrator::Euler,
    ),
    ("lagrange-rk4", ModelKind::Lagrange, Integrator::Rk4),
    ("lagrange-euler", ModelKind::Lagrange, Integrator::Euler),
    (
        "lagrange-printed-rk4",
        ModelKind::LagrangePrinted,
        Integrator::Rk4,
    ),
];

/// A ready-to-run workload: a simulator at its start, copied for each batch.
#[derive(Clone, Copy, Debug)]
pub struct Workload {
    start: Simulator,
    inputs: [[f64; 4]; 2],
}

impl Workload {
    /// The workload `name` (one of [`WORKLOADS`]) on the default vehicle at
    /// dt = 1 ms; `None` for an unknown name.
    pub fn named(name: &str) -> Option<Result<Workload, SimError>> {
        let (_, kind, integrator) = WORKLOADS.iter().find(|(n, _, _)| *n == name)?;
        Some(Workload::new(*kind, *integrator))
    }

    /// The workload for `kind` and `integrator`.
    // SimError carries the last good state by value: core has no allocator to box it.
    #[allow(clippy::result_large_err)]
    pub fn new(kind: ModelKind, integrator: Integrator) -> Result<Workload, SimError> {
        let params = VehicleParams::default();
        let mut s0 = hover_state(&params, Vector3::zeros());
        s0.body_rates = Vector3::new(0.01, -0.02, 0.03);
        let hover = params.hover_rotor_speed_rad_s();
        let inputs = [
            [hover * 1.001, hover, hover * 0.999, hover],
            [hover * 0.999, hover, hover * 1.001, hover],
        ];
        let start = Simulator::new(kind.build(params), integrator, 1e-3, &s0)?;
        Ok(Workload { start, inputs })
    }

    /// Run one batch of [`BATCH_STEPS`] steps; returns the final roll angle
    /// \[rad\], which callers should pass to a black box so that the work is
    /// not optimised away.
    #[allow(clippy::result_large_err)]
    pub fn run_batch(&self) -> Result<f64, SimError> {
        let mut sim = self.start;
        for i in 0..BATCH_STEPS {
            if i % SWITCH_EVERY == 0 {
                sim.set_rotor_speeds(self.inputs[(i / SWITCH_EVERY % 2) as usize])?;
            }
            sim.step()?;
        }
        Ok(sim.state().euler.x)
    }

    /// The workload's speed [steps/s]: batches run untimed for
    /// [`WARM_UP_S`], then for `seconds` [s] [`TIMED_RUNS`] times; the
    /// faster timed run counts. `now_s` is the caller's clock [s] (the core
    /// has none): `quadlab bench` passes a monotonic clock, the browser
    /// `performance.now()`, so both time the same way.
    #[allow(clippy::result_large_err)]
    pub fn steps_per_second(
        &self,
        seconds: f64,
        mut now_s: impl FnMut() -> f64,
    ) -> Result<f64, SimError> {
        let mut sink = 0.0;
        let warm_up_s = now_s();
        while now_s() - warm_up_s < WARM_UP_S {
            sink += self.run_batch()?;
        }
        let mut best = 0.0_f64;
        for _ in 0..TIMED_RUNS {
            let start_s = now_s();
            let mut steps = 0u64;
            loop {
                sink += self.run_batch()?;
                steps += u64::from(BATCH_STEPS);
                let elapsed_s = now_s() - start_s;
                if elapsed_s >= seconds {
                    best = best.max(steps as f64 / elapsed_s);
                    break;
                }
            }
        }
        core::hint::black_box(sink);
        Ok(best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_workload_runs_and_is_deterministic() {
        for (name, _, _) in WORKLOADS {
            let w = Workload::named(name).expect("known").expect("valid");
            let a = w.run_batch().expect("runs");
            let b = w.run_batch().expect("runs");
            assert!(a.is_finite(), "{name}");
            // The same batch from the same start: bit-identical.
            assert_eq!(a.to_bits(), b.to_bits(), "{name}");
            // The inputs differ between rotors, so the roll really moves.
            assert!(a != 0.0, "{name}: no motion");
        }
        assert!(Workload::named("nope").is_none());
    }

    #[test]
    fn steps_per_second_counts_the_timed_batches_on_the_callers_clock() {
        let w = Workload::named("newton-euler-rk4")
            .expect("known")
            .expect("valid");
        // A clock that moves 0.25 s at every reading: one warm-up batch,
        // then four batches in each 1 s run.
        let mut t = -0.25;
        let mut clock = || {
            t += 0.25;
            t
        };
        let sps = w.steps_per_second(1.0, &mut clock).expect("runs");
        assert_eq!(sps, f64::from(4 * BATCH_STEPS));
        // The warm-up read the clock three times (start, and before and
        // after its batch), each run five (start, and after each batch).
        assert_eq!(clock(), 0.25 * f64::from(3 + TIMED_RUNS * 5));
    }
}
