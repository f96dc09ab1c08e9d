//! Fixed flight-stack workloads, so that `quadlab bench` (native) and the
//! browser build (wasm, `cargo xtask bench`) time exactly the same work —
//! the issue's "auto-tune ≤ 0.5 s in the browser" and "10 000 closed-loop
//! 5 s roll steps ≤ 10 s on one core". Timing is the caller's: the core has
//! no clock. The setup is `examples/scenarios/fig8-roll-step.toml`: the
//! default vehicle hovering at 1 m, a 10° roll step at 0.5 s, ideal sensors,
//! auto-tuned PIDs, plant at dt = 1 ms, stabilizer at 10 ms.
// The errors are small; `no_std` has no `Box`.
#![allow(clippy::result_large_err)]

use nalgebra::Vector3;

use crate::analysis::autotune::{TuneError, TuneSetup, TuneSpec, tune_axes};
use crate::flight::commander::{Axis, Reference, ReferenceStep};
use crate::flight::controller::ControllerConfig;
use crate::flight::estimator::Estimator;
use crate::flight::stabilizer::{StabilizerConfig, default_controller_config};
use crate::flight::supervisor::SupervisorConfig;
use crate::flight::types::{FlightMode, Setpoint};
use crate::model::actuator::ThrustCurve;
use crate::model::newton_euler::Dynamics;
use crate::model::params::VehicleParams;
use crate::sim::closed_loop::{ClosedLoop, ClosedLoopConfig, ClosedLoopError, Plant};
use crate::sim::{ModelKind, hover_state};

/// Plant steps of one roll-step run (5 s at 1 ms).
pub const ROLL_STEP_STEPS: u32 = 5000;

fn setup() -> (VehicleParams, Plant, crate::model::state::State) {
    // Validated like a scenario file's vehicle (LU inverse of the mixer),
    // so the workload is bit-identical to `fig8-roll-step.toml`.
    let params = VehicleParams::new(crate::model::params::VehiclePreset::PaperEq9.spec())
        .unwrap_or_default();
    let plant = Plant::Free(ModelKind::NewtonEuler.build(params));
    let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
    (params, plant, x0)
}

/// One auto-tune of roll, pitch, yaw and altitude with the default targets.
pub fn autotune_all_axes() -> Result<ControllerConfig, TuneError> {
    let (params, plant, x0) = setup();
    let curve = ThrustCurve::example();
    let base = default_controller_config(&params, &curve);
    let xv = plant.vector_from_state(&x0).map_err(|_| TuneError::Model)?;
    let setup = TuneSetup::hover(&plant, &params, curve, &xv, 0.01, None, base)?;
    let mut out = [None; 4];
    tune_axes(
        &setup,
        &Axis::ALL.map(|a| (a, TuneSpec::default_for(a))),
        &mut out,
    )
}

/// The roll-step simulator at t = 0 with `controller` (from
/// [`autotune_all_axes`]); copy it for each run.
pub fn roll_step_simulator(controller: ControllerConfig) -> Result<ClosedLoop, ClosedLoopError> {
    let (params, plant, x0) = setup();
    let mut reference = Reference::hold(Setpoint {
        euler_rad: Vector3::zeros(),
        altitude_m: 1.0,
        mode: FlightMode::Stabilize,
    });
    reference.add_step(ReferenceStep {
        t_s: 0.5,
        axis: Axis::Roll,
        value: 10f64.to_radians(),
    });
    let stab = StabilizerConfig {
        control_period_s: 0.01,
        controller,
        supervisor: SupervisorConfig::default(),
    };
    ClosedLoop::new(
        plant,
        params,
        ThrustCurve::example(),
        stab,
        Estimator::Ideal,
        reference,
        ClosedLoopConfig::default(),
        &x0,
    )
}

/// Runs one 5 s roll step from `start`; returns the final roll \[rad\]
/// (pass it to a black box so the work is not optimised away).
pub fn run_roll_step(start: &ClosedLoop) -> Result<f64, ClosedLoopError> {
    let mut sim = *start;
    for _ in 0..ROLL_STEP_STEPS {
        sim.step()?;
    }
    Ok(sim.state().euler.x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn workloads_run_and_reach_the_step() {
        let Ok(cfg) = autotune_all_axes() else {
            panic!()
        };
        let Ok(sim) = roll_step_simulator(cfg) else {
            panic!()
        };
        let Ok(phi) = run_roll_step(&sim) else {
            panic!()
        };
        // Settled (≈ 1.2 s) well before 5 s: within the 2 % band of 10°.
        assert!((phi / 10f64.to_radians() - 1.0).abs() < 0.02, "{phi}");
    }
}
