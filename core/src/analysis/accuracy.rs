//! How accurate an integrator is: a torque-free tumble of the vehicle
//! stepped with one integrator at `dt`, against RK4 at `dt / 10` (lesson 10,
//! the `sim::Simulator::step` exercise).
//!
//! With no torque the body rates obey Euler's equations alone and the
//! rotational kinetic energy ½ ωᵀ I ω is conserved, so its drift measures
//! the integrator, and so does the attitude error against the fine run.
#![allow(clippy::result_large_err)] // SimError carries the last good state, as in sim

use nalgebra::Vector3;

use crate::model::params::VehicleParams;
use crate::sim::integrate::Integrator;
use crate::sim::{ModelKind, SimError, Simulator, hover_state};

/// The tumble's spin axis (body frame, normalised before use).
pub const TUMBLE_AXIS: [f64; 3] = [0.3, -0.2, 1.0];

/// How many RK4 steps of the reference make one step of the run.
pub const REFERENCE_SUBSTEPS: u32 = 10;

/// What [`tumble_accuracy`] measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TumbleAccuracy {
    /// The largest attitude error max |η − η_ref| over the run \[rad\].
    pub max_attitude_error_rad: f64,
    /// Relative change of ½ ωᵀ I ω from the start to the last step [1].
    pub energy_drift: f64,
    /// The run's last Euler angles (φ, θ, ψ) \[rad\].
    pub final_euler_rad: Vector3<f64>,
    /// Steps taken.
    pub steps: u64,
    /// Why the run stopped before `duration_s`, if it did (the figures
    /// above then cover the steps before).
    pub stopped: Option<SimError>,
}

/// Rotational kinetic energy ½ ωᵀ I ω \[J\] of body rates `omega_rad_s`
/// for the principal inertias `inertia_kg_m2` [kg m²].
pub fn rotational_energy_j(inertia_kg_m2: &Vector3<f64>, omega_rad_s: &Vector3<f64>) -> f64 {
    0.5 * omega_rad_s.dot(&inertia_kg_m2.component_mul(omega_rad_s))
}

/// A torque-free tumble of `params`' vehicle (Newton–Euler, from hover at
/// the origin with ω along [`TUMBLE_AXIS`] of size `rate_rad_s`) for
/// `duration_s` with `integrator` at `dt_s`, against RK4 at
/// `dt_s / REFERENCE_SUBSTEPS` stepped in lockstep. `on_step(t, error)` is
/// called at t = 0 and after every step with the attitude error \[rad\].
/// Fails only if a run cannot start (`dt_s` not finite and > 0).
pub fn tumble_accuracy(
    params: &VehicleParams,
    integrator: Integrator,
    dt_s: f64,
    rate_rad_s: f64,
    duration_s: f64,
    mut on_step: impl FnMut(f64, f64),
) -> Result<TumbleAccuracy, SimError> {
    let mut s0 = hover_state(params, Vector3::zeros());
    let axis = Vector3::from(TUMBLE_AXIS);
    s0.body_rates = axis / axis.norm() * rate_rad_s;
    let model = ModelKind::NewtonEuler.build(*params);
    let mut run = Simulator::new(model, integrator, dt_s, &s0)?;
    let mut reference = Simulator::new(
        model,
        Integrator::Rk4,
        dt_s / f64::from(REFERENCE_SUBSTEPS),
        &s0,
    )?;
    let inertia = params.inertia_kg_m2();
    let e0 = rotational_energy_j(&inertia, &s0.body_rates);
    let n = libm::round(duration_s / dt_s);
    let n = if n.is_finite() && n > 0.0 {
        n as u64
    } else {
        0
    };
    let mut out = TumbleAccuracy {
        max_attitude_error_rad: 0.0,
        energy_drift: 0.0,
        final_euler_rad: s0.euler,
        steps: 0,
        stopped: None,
    };
    on_step(0.0, 0.0);
    'steps: for _ in 0..n {
        if let Err(e) = run.step() {
            out.stopped = Some(e);
            break;
        }
        for _ in 0..REFERENCE_SUBSTEPS {
            if let Err(e) = reference.step() {
                out.stopped = Some(e);
                break 'steps;
            }
        }
        out.steps += 1;
        let (a, b) = (run.state(), reference.state());
        let err = (a.euler - b.euler).amax();
        out.max_attitude_error_rad = out.max_attitude_error_rad.max(err);
        out.final_euler_rad = a.euler;
        let e = rotational_energy_j(&inertia, &a.body_rates);
        out.energy_drift = (e - e0) / e0.abs().max(1e-30);
        on_step(run.time_s(), err);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Explicit Euler is first order and RK4 fourth: halving dt halves
    /// Euler's error and cuts RK4's about sixteen-fold; Euler gains energy
    /// on a free rotation (its error grows the rates), RK4 barely drifts.
    #[test]
    fn orders_and_energy_drift() {
        let p = VehicleParams::default();
        let run = |i, dt| {
            let mut calls = 0u64;
            let Ok(a) = tumble_accuracy(&p, i, dt, 3.0, 2.0, |_, _| calls += 1) else {
                panic!()
            };
            assert_eq!(calls, a.steps + 1);
            assert!(a.stopped.is_none());
            a
        };
        let (e1, e2) = (run(Integrator::Euler, 0.01), run(Integrator::Euler, 0.005));
        let ratio = e1.max_attitude_error_rad / e2.max_attitude_error_rad;
        assert!((1.7..2.3).contains(&ratio), "{ratio}");
        // Measured: +0.74 % after 2 s at 10 ms and 3 rad/s.
        assert!(e1.energy_drift > 0.005, "{e1:?}");
        let (r1, r2) = (run(Integrator::Rk4, 0.02), run(Integrator::Rk4, 0.01));
        let ratio = r1.max_attitude_error_rad / r2.max_attitude_error_rad;
        assert!((10.0..22.0).contains(&ratio), "{ratio}");
        assert!(r2.energy_drift.abs() < 1e-6, "{r2:?}");
        assert_eq!(r2.steps, 200);
        // The energy is ½ ωᵀ I ω.
        let i = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(rotational_energy_j(&i, &Vector3::new(1.0, 1.0, 1.0)), 3.0);
        assert!(tumble_accuracy(&p, Integrator::Rk4, 0.0, 3.0, 2.0, |_, _| {}).is_err());
    }
}
